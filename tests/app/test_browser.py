"""The dashboard in a real browser: `streamlit run` on 127.0.0.1, Debian's chromium + chromedriver.

Uploads a dataset bag through the page's own <input type=file>, waits for the
Mission page's Table 6 card and checks its numbers against `uuvlab score`,
and saves a screenshot of each page under tests/artifacts/.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request

import pytest

from .conftest import APP, DATASETS, REPO, cli_table6

CHROMIUM = shutil.which("chromium")
DRIVER = shutil.which("chromedriver")
ARTIFACTS = REPO / "tests" / "artifacts"
UPLOAD = DATASETS / "paper" / "case-1.bag"

pytestmark = pytest.mark.skipif(
    not (CHROMIUM and DRIVER),
    reason="Debian chromium / chromium-driver not installed (scripts/system-packages.txt; make setup installs them)",
)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_health(url: str, proc: subprocess.Popen, limit_s: float = 60.0) -> None:
    end = time.monotonic() + limit_s
    while time.monotonic() < end:
        if proc.poll() is not None:
            raise AssertionError(f"streamlit exited with {proc.returncode}")
        try:
            with urllib.request.urlopen(url + "/_stcore/health", timeout=2) as r:
                if r.status == 200:
                    return
        except OSError:
            time.sleep(0.3)
    raise AssertionError("streamlit did not become healthy")


@pytest.fixture
def server(tmp_path):
    """`streamlit run app/streamlit_app.py` on a free port; the datasets minus the bag the test uploads."""
    ds = tmp_path / "datasets"
    shutil.copytree(DATASETS, ds)
    (ds / "paper" / UPLOAD.name).unlink()
    port = _free_port()
    env = dict(
        os.environ,
        UUVLAB_WORKSPACE=str(tmp_path / "ws"),
        UUVLAB_DATASETS=str(ds),
        UUVLAB_CACHE_DIR=str(tmp_path / "cache"),
    )
    log = (tmp_path / "streamlit.log").open("wb")
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "streamlit",
            "run",
            str(APP),
            "--server.address",
            "127.0.0.1",
            "--server.port",
            str(port),
            "--server.headless",
            "true",
            "--browser.gatherUsageStats",
            "false",
        ],
        cwd=REPO,
        env=env,
        stdout=log,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    try:
        url = f"http://127.0.0.1:{port}"
        _wait_health(url, proc)
        yield url
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=15)
        log.close()


@pytest.fixture
def browser(tmp_path):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in (
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-dev-shm-usage",
        f"--user-data-dir={tmp_path / 'chromium-profile'}",
        "--window-size=1500,2200",
    ):
        opts.add_argument(flag)
    drv = webdriver.Chrome(service=Service(DRIVER), options=opts)
    drv.set_page_load_timeout(60)
    try:
        yield drv
    finally:
        drv.quit()


def _wait(drv, css: str, limit_s: float = 60.0, text: str | None = None):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support import expected_conditions as EC
    from selenium.webdriver.support.ui import WebDriverWait

    wait = WebDriverWait(drv, limit_s)
    if text is not None:
        wait.until(EC.text_to_be_present_in_element((By.CSS_SELECTOR, css), text))
    return wait.until(EC.presence_of_element_located((By.CSS_SELECTOR, css)))


def _settle(drv, limit_s: float = 60.0) -> None:
    """Wait until the app has finished its script run (no running indicator), then let plots draw."""
    from selenium.webdriver.support.ui import WebDriverWait

    time.sleep(0.5)
    WebDriverWait(drv, limit_s).until(
        lambda d: d.execute_script("return document.querySelector('[data-testid=\"stStatusWidget\"]') === null")
    )
    time.sleep(1.5)
    from selenium.webdriver.common.by import By

    shown = drv.find_elements(By.CSS_SELECTOR, '[data-testid="stException"]')
    assert not shown, shown[0].text


def _open_page(drv, title: str) -> None:
    from selenium.webdriver.common.by import By

    links = drv.find_elements(By.CSS_SELECTOR, '[data-testid="stSidebarNav"] a')
    link = next(a for a in links if a.text.strip().splitlines()[-1].strip() == title)
    link.click()
    _settle(drv)


def test_upload_table6_and_screenshots(server, browser, tmp_path):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    drv = browser
    drv.get(server)
    _wait(drv, '[data-testid="stFileUploaderDropzoneInput"]').send_keys(str(UPLOAD))
    # the Logs page shows the uploaded log's topics
    _wait(drv, '[data-testid="stMain"]', text="/compass/heading", limit_s=90)
    _settle(drv)
    assert "case-1.bag" in drv.find_element(By.CSS_SELECTOR, '[data-testid="stMain"]').text
    drv.save_screenshot(str(ARTIFACTS / "logs.png"))

    _open_page(drv, "Mission")
    _wait(drv, ".st-key-table6 [data-testid='stMetricValue']", limit_s=90)
    _settle(drv)
    values = [
        e.text.strip() for e in drv.find_elements(By.CSS_SELECTOR, ".st-key-table6 [data-testid='stMetricValue']")
    ]
    want = cli_table6(UPLOAD, tmp_path)
    assert values == [want["max"], want["mean"], want["std"], want["result"]]
    assert len(drv.find_elements(By.CSS_SELECTOR, '[data-testid="stPlotlyChart"]')) >= 7
    drv.save_screenshot(str(ARTIFACTS / "mission.png"))

    _open_page(drv, "Replay")
    _wait(drv, '[data-testid="stMain"]', text="IDENTICAL", limit_s=90)
    _settle(drv)
    drv.save_screenshot(str(ARTIFACTS / "replay.png"))
    # what-if: a shorter planning distance, through the form's real input
    box = drv.find_element(By.CSS_SELECTOR, 'input[aria-label="planning distance p (m)"]')
    box.send_keys(Keys.CONTROL, "a")
    box.send_keys("5", Keys.TAB)
    next(b for b in drv.find_elements(By.CSS_SELECTOR, "button") if "Re-run with these settings" in b.text).click()
    _wait(drv, '[data-testid="stMain"]', text="DIVERGED: re-run with planner.planning_distance_m = 5.0", limit_s=90)
    _settle(drv)
    drv.save_screenshot(str(ARTIFACTS / "replay-whatif.png"))

    _open_page(drv, "Campaign")
    next(b for b in drv.find_elements(By.CSS_SELECTOR, "button") if b.text.strip() == "Score").click()
    _wait(drv, '[data-testid="stMain"]', text="Scoreboard", limit_s=180)
    _settle(drv)
    main = drv.find_element(By.CSS_SELECTOR, '[data-testid="stMain"]').text
    assert "15 of 15 runs" in main  # the 2 paper runs left in the copy + the 13 pool runs
    drv.save_screenshot(str(ARTIFACTS / "campaign.png"))
