"""Remake the README's dashboard screenshots (docs/dashboard-*.png) in headless Chromium.

Starts `streamlit run app/streamlit_app.py` on a free 127.0.0.1 port with a
throw-away workspace, uploads a pool-campaign run through the page's file
input, and saves the Mission page and a what-if Replay (planning distance
10 m -> 5 m). Needs Debian's chromium and chromium-driver.

    .venv/bin/python scripts/dashboard_screenshots.py
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.app.test_browser import CHROMIUM, DRIVER, _free_port, _open_page, _settle, _wait, _wait_health  # noqa: E402

RUN = REPO / "datasets" / "pool-campaign" / "01-case1-left.bag"


def main() -> int:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    tmp = Path(tempfile.mkdtemp(prefix="uuvlab-shots-"))
    port = _free_port()
    env = dict(os.environ, UUVLAB_WORKSPACE=str(tmp / "ws"))
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "streamlit",
            "run",
            str(REPO / "app" / "streamlit_app.py"),
            "--server.address",
            "127.0.0.1",
            "--server.port",
            str(port),
            "--server.headless",
            "true",
        ],
        cwd=REPO,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    drv = None
    try:
        url = f"http://127.0.0.1:{port}"
        _wait_health(url, proc)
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
            f"--user-data-dir={tmp / 'profile'}",
            "--window-size=1400,2500",
        ):
            opts.add_argument(flag)
        drv = webdriver.Chrome(service=Service(DRIVER), options=opts)
        drv.get(url)
        _wait(drv, '[data-testid="stFileUploaderDropzoneInput"]').send_keys(str(RUN))
        _wait(drv, '[data-testid="stMain"]', text="/compass/heading", limit_s=90)
        _settle(drv)
        _open_page(drv, "Mission")
        _wait(drv, ".st-key-table6 [data-testid='stMetricValue']", limit_s=90)
        _settle(drv)
        drv.save_screenshot(str(REPO / "docs" / "dashboard-mission.png"))
        _open_page(drv, "Replay")
        box = drv.find_element(By.CSS_SELECTOR, 'input[aria-label="planning distance p (m)"]')
        box.send_keys(Keys.CONTROL, "a")
        box.send_keys("5", Keys.TAB)
        next(b for b in drv.find_elements(By.CSS_SELECTOR, "button") if "Re-run with these settings" in b.text).click()
        _wait(drv, '[data-testid="stMain"]', text="DIVERGED", limit_s=90)
        _settle(drv)
        drv.save_screenshot(str(REPO / "docs" / "dashboard-replay.png"))
    finally:
        if drv is not None:
            drv.quit()
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=15)
    print("wrote docs/dashboard-mission.png, docs/dashboard-replay.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
