"""Remake the README's dashboard screenshots (docs/dashboard-*.png) in headless Chromium.

Starts `streamlit run app/streamlit_app.py` on a free 127.0.0.1 port with a
throw-away workspace, uploads a pool-campaign run through the page's file
input, and saves the Mission page and a what-if Replay (planning distance
10 m -> 5 m). Needs Debian's chromium and chromium-driver.

    .venv/bin/python scripts/dashboard_screenshots.py
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RUN = REPO / "datasets" / "pool-campaign" / "01-case1-left.bag"


def main() -> int:
    """Take both screenshots; 0 when written."""
    sys.path.insert(0, str(REPO))  # from a checkout: this repository's uuvlab, installed or not
    from uuvlab.devtools import browser as web

    tmp = Path(tempfile.mkdtemp(prefix="uuvlab-shots-"))
    env = dict(os.environ, UUVLAB_WORKSPACE=str(tmp / "ws"))
    app = REPO / "app" / "streamlit_app.py"
    with web.streamlit_server(app, env, cwd=REPO) as url, web.chromium(tmp / "profile", (1400, 2500)) as drv:
        drv.get(url)
        web.wait_for(drv, '[data-testid="stFileUploaderDropzoneInput"]').send_keys(str(RUN))
        # the run is one of the datasets: the upload selects that library entry in the sidebar
        web.wait_for(drv, '[data-testid="stSidebar"]', text=RUN.name, limit_s=90)
        web.settle(drv)
        web.open_page(drv, "Mission", limit_s=90)
        web.wait_for(drv, ".st-key-table6 [data-testid='stMetricValue']", limit_s=90)
        web.settle(drv)
        drv.save_screenshot(str(REPO / "docs" / "dashboard-mission.png"))
        web.open_page(drv, "Replay", limit_s=90)
        web.set_number(drv, "planning distance p (m)", "5")
        web.click_button(drv, "Re-run with these settings", exact=False)
        web.wait_for(drv, '[data-testid="stMain"]', text="DIVERGED", limit_s=90)
        web.settle(drv)
        drv.save_screenshot(str(REPO / "docs" / "dashboard-replay.png"))
    print("wrote docs/dashboard-mission.png, docs/dashboard-replay.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
