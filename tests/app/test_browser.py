"""The dashboard in a real browser: `streamlit run` on 127.0.0.1, Debian's chromium + chromedriver.

Uploads a dataset bag through the page's own <input type=file>, waits for the
Mission page's Table 6 card and checks its numbers against `uuvlab score`,
and saves a screenshot of each page under tests/artifacts/. Every wait is on
a condition of the page (uuvlab.devtools.browser), never a fixed pause.
"""

from __future__ import annotations

import shutil

import pytest

from tests.browser import needs_browser
from uuvlab.devtools import browser as web

from .conftest import DATASETS, REPO, cli_table6

ARTIFACTS = REPO / "tests" / "artifacts"
UPLOAD = DATASETS / "paper" / "case-1.bag"
TABLE6_VALUES = ".st-key-table6 [data-testid='stMetricValue']"

pytestmark = needs_browser


@pytest.fixture
def server(tmp_path):
    """`streamlit run app/streamlit_app.py` on a free port; the datasets minus the bag the test uploads."""
    ds = tmp_path / "datasets"
    shutil.copytree(DATASETS, ds)
    (ds / "paper" / UPLOAD.name).unlink()
    with web.dashboard(tmp_path, ds) as url:
        yield url


@pytest.fixture
def browser(tmp_path):
    """A headless Chromium with a profile of its own."""
    with web.chromium(tmp_path / "chromium-profile", window_size=(1500, 2200)) as drv:
        yield drv


def test_upload_table6_and_screenshots(server, browser, tmp_path):
    from selenium.webdriver.common.by import By

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    drv = browser
    drv.get(server)
    web.wait_for(drv, '[data-testid="stFileUploaderDropzoneInput"]').send_keys(str(UPLOAD))
    # the upload becomes the sidebar's log (a dataset's topics are on the page before: not a sign)
    web.wait_for(drv, '[data-testid="stSidebar"]', text="upload: case-1.bag", limit_s=90)
    web.settle(drv)
    main = web.main_text(drv)
    assert "case-1.bag" in main and "/compass/heading" in main  # the uploaded log's details and topics
    drv.save_screenshot(str(ARTIFACTS / "logs.png"))

    web.open_page(drv, "Mission", limit_s=90)
    web.wait_for(drv, TABLE6_VALUES, limit_s=90)
    web.settle(drv)
    values = [e.text.strip() for e in drv.find_elements(By.CSS_SELECTOR, TABLE6_VALUES)]
    want = cli_table6(UPLOAD, tmp_path)
    assert values == [want["max"], want["mean"], want["std"], want["result"]]
    # the main figure (heading, deviation, alpha3, offset on one time axis) and the open tab's
    assert len(drv.find_elements(By.CSS_SELECTOR, '[data-testid="stPlotlyChart"]')) == 2
    drv.save_screenshot(str(ARTIFACTS / "mission.png"))

    web.open_page(drv, "Replay", limit_s=90)
    web.wait_for(drv, '[data-testid="stMain"]', text="IDENTICAL", limit_s=90)
    web.settle(drv)
    drv.save_screenshot(str(ARTIFACTS / "replay.png"))
    # what-if: a shorter planning distance, through the form's real input
    web.set_number(drv, "planning distance p (m)", "5")
    web.click_button(drv, "Re-run with these settings", exact=False)
    web.wait_for(
        drv, '[data-testid="stMain"]', text="DIVERGED: re-run with planner.planning_distance_m = 5.0", limit_s=90
    )
    web.settle(drv)
    drv.save_screenshot(str(ARTIFACTS / "replay-whatif.png"))

    web.open_page(drv, "Campaign")
    web.click_button(drv, "Score")
    web.wait_for(drv, '[data-testid="stMain"]', text="Scoreboard", limit_s=180)
    web.settle(drv, limit_s=180)
    assert "15 of 15 runs" in web.main_text(drv)  # the 2 paper runs left in the copy + the 13 pool runs
    drv.save_screenshot(str(ARTIFACTS / "campaign.png"))
    # every page of this visit drew its plots without running the browser out of WebGL contexts (a
    # WebGL figure takes one and the browser keeps ~16: back and forth is where they used to run out)
    for title in ("Mission", "Replay", "Mission", "Replay"):
        web.open_page(drv, title, limit_s=90)
    console = web.console_lines(drv)
    assert not [line for line in console if "Too many active WebGL contexts" in line], console


# page -> its Plotly charts at least (no campaign yet; Compare runs before any run is picked)
PAGES = {"Logs": 0, "Mission": 2, "Replay": 1, "Campaign": 0, "Compare runs": 0}


def test_every_page_at_800_and_1400_px(server, tmp_path):
    """Screenshots of every page at a narrow and a wide window (tests/artifacts/<page>-<width>.png, looked
    at by a person); the sidebar leaves the plots at least 540 px at 800 px, and no page shows an error."""
    from selenium.webdriver.common.by import By

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    for width in (800, 1400):
        with web.chromium(tmp_path / f"profile-{width}", window_size=(width, 1800)) as drv:
            drv.get(server)
            web.wait_drawn(drv, "Logs")
            main = drv.find_element(By.CSS_SELECTOR, '[data-testid="stMain"]')
            assert main.size["width"] >= min(540, width), main.size
            for title in PAGES:
                if title != "Logs":
                    _open_sidebar(drv)  # the page links are in the sidebar (folded away on a narrow screen)
                    web.nav_link(drv, title).click()
                web.wait_drawn(drv, title, charts=PAGES[title])
                assert not drv.find_elements(By.CSS_SELECTOR, '[data-testid="stException"]')
                drv.save_screenshot(str(ARTIFACTS / f"{title.lower().replace(' ', '-')}-{width}.png"))


def _open_sidebar(drv) -> None:
    """Unfold the sidebar when it is folded away (a person's click on its expand button)."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    def links_shown(d) -> bool:
        return any(a.is_displayed() for a in d.find_elements(By.CSS_SELECTOR, '[data-testid="stSidebarNav"] a'))

    if not links_shown(drv):
        drv.find_element(By.CSS_SELECTOR, '[data-testid="stExpandSidebarButton"]').click()
        WebDriverWait(drv, 30).until(links_shown)
