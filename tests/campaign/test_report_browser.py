"""The HTML scoreboard in a real browser 1280 px wide: nothing wider than the window (issue 23)."""

from __future__ import annotations

from pathlib import Path

from tests.browser import needs_browser
from uuvlab.campaign.report import write_html
from uuvlab.devtools import browser as web

from .test_not_evaluated import _board

pytestmark = needs_browser


def test_the_scoreboard_fits_1280_px(tmp_path: Path) -> None:
    page = write_html(_board(tmp_path), tmp_path / "board.html", "uuvlab scoreboard: a campaign", ["window: whole"])
    with web.chromium(tmp_path / "profile", window_size=(1280, 900)) as drv:
        drv.get(page.as_uri())
        inner = drv.execute_script("return window.innerWidth")
        wide = drv.execute_script("return document.documentElement.scrollWidth")
        table = drv.execute_script("return document.querySelector('table').getBoundingClientRect().right")
        why = drv.execute_script("return document.querySelector('tr:nth-child(3) td:last-child').textContent")
    assert inner <= 1280 and wide <= inner and table <= inner, (inner, wide, table)
    assert why.startswith(("no heading controller engaged", "std deviation"))
