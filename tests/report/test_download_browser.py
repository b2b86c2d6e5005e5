"""The Mission page's report button in a real browser: a click downloads the report, built on
Streamlit's own deferred-download path (the callable on the server's thread, no script run).

``streamlit run`` on 127.0.0.1 with the paper datasets, headless Chromium
(uuvlab.devtools.browser) told by CDP to save downloads in a folder; the wait is
on the file being there, whole (Chromium writes ``*.crdownload`` first).
"""

from __future__ import annotations

import shutil

import pytest

from tests.browser import needs_browser
from uuvlab.devtools import browser as web
from uuvlab.report.build import build_report

from .conftest import CASE1, DATASETS

pytestmark = needs_browser


@pytest.fixture
def server(tmp_path):
    ds = tmp_path / "datasets"
    shutil.copytree(DATASETS / "paper", ds / "paper")
    with web.dashboard(tmp_path, ds) as url:
        yield url, ds / "paper" / CASE1.name


def test_mission_button_downloads_the_report(server, tmp_path) -> None:
    from selenium.webdriver.support.ui import WebDriverWait

    url, log = server
    downloads = tmp_path / "downloads"
    downloads.mkdir()
    with web.chromium(tmp_path / "profile", window_size=(1400, 1800)) as drv:
        drv.execute_cdp_cmd("Browser.setDownloadBehavior", {"behavior": "allow", "downloadPath": str(downloads)})
        drv.get(url)
        web.wait_drawn(drv, "Logs")
        web.open_page(drv, "Mission", limit_s=120)
        web.wait_for(drv, '[data-testid="stMain"]', text="case-1.bag", limit_s=120)
        web.click_button(drv, "Download report (HTML)")
        target = downloads / "case-1-report.html"
        WebDriverWait(drv, 180).until(lambda _: target.exists() and not list(downloads.glob("*.crdownload")))
    html = target.read_text(encoding="utf-8")
    command = f"uuvlab report {log} --html case-1-report.html"
    assert html == build_report(log, command=command).html  # what `uuvlab report` makes of the same log
