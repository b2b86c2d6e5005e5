"""The closed-loop what-if panel in a real browser (headless Chromium, `streamlit run`): a PID
what-if on the Replay page shows the credibility verdict before the Table 6 rows and draws the
overlays. Waits are on conditions of the page (uuvlab.devtools.browser), never fixed pauses."""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.browser import needs_browser
from uuvlab.devtools import browser as web

REPO = Path(__file__).resolve().parents[2]
UPLOAD = REPO / "datasets" / "paper" / "case-1.bag"
ARTIFACTS = REPO / "tests" / "artifacts"

pytestmark = needs_browser


@pytest.fixture
def server(tmp_path: Path) -> Iterator[str]:
    """The dashboard on a free port, its library the datasets minus the bag the test uploads."""
    ds = tmp_path / "datasets"
    shutil.copytree(REPO / "datasets", ds)
    (ds / "paper" / UPLOAD.name).unlink()
    with web.dashboard(tmp_path, ds) as url:
        yield url


def test_pid_whatif_shows_the_verdict_then_the_rows_and_the_overlays(server: str, tmp_path: Path) -> None:
    from selenium.webdriver.common.by import By

    with web.chromium(tmp_path / "profile", window_size=(1500, 4000)) as drv:
        d: Any = drv
        d.get(server)
        web.wait_for(d, '[data-testid="stFileUploaderDropzoneInput"]').send_keys(str(UPLOAD))
        web.wait_for(d, '[data-testid="stSidebar"]', text="upload: case-1.bag", limit_s=120)
        web.open_page(d, "Replay", limit_s=120)
        web.wait_for(d, '[data-testid="stMain"]', text="IDENTICAL", limit_s=120)
        web.set_number(d, "PID kp", "0.8")
        web.click_button(d, "Re-run with these settings", exact=False)
        web.wait_for(d, '[data-testid="stMain"]', text="Credibility: EXACT", limit_s=180)
        web.settle(d, limit_s=180)
        # the verdict, then the Table 6 grid (drawn on a canvas: placed, not read), then the overlays
        alert = next(
            a for a in d.find_elements(By.CSS_SELECTOR, '[data-testid="stAlert"]') if "Credibility: EXACT" in a.text
        )
        top = alert.location["y"]
        grids = [g for g in d.find_elements(By.CSS_SELECTOR, '[data-testid="stDataFrame"]') if g.location["y"] > top]
        charts = [c for c in d.find_elements(By.CSS_SELECTOR, '[data-testid="stPlotlyChart"]') if c.location["y"] > top]
        assert grids and min(g.location["y"] for g in grids) < min(c.location["y"] for c in charts)
        assert len(charts) >= 5  # heading, deviation, alpha3, lateral offset, path (and the replay's overlays)
        assert "baseline reproduces the recording bit for bit" in alert.text
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        d.save_screenshot(str(ARTIFACTS / "replay-resim.png"))
