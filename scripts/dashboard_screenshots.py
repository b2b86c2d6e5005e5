"""Remake the README's dashboard screenshots (docs/dashboard-*.png) in headless Chromium.

Scores datasets/ with `uuvlab score` into a throw-away workspace (its default
database: the dashboard's), starts `streamlit run app/streamlit_app.py` on a free
127.0.0.1 port over it, uploads a pool-campaign run through the page's file input,
and saves the Mission page, a what-if Replay (planning distance 10 m -> 5 m) and
the Campaign page (the campaign scored last, shown with no flag). Needs Debian's
chromium and chromium-driver.

    .venv/bin/python scripts/dashboard_screenshots.py
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RUN = REPO / "datasets" / "pool-campaign" / "01-case1-left.bag"


def main() -> int:
    """Take the three screenshots; 0 when written."""
    sys.path.insert(0, str(REPO))  # from a checkout: this repository's uuvlab, installed or not
    from uuvlab.devtools import browser as web

    tmp = Path(tempfile.mkdtemp(prefix="uuvlab-shots-"))
    env = dict(os.environ, UUVLAB_WORKSPACE=str(tmp / "ws"))
    for folder in ("paper", "pool-campaign"):  # the pool campaign last: the page opens on it
        score = [sys.executable, "-m", "uuvlab.cli", "score", str(REPO / "datasets" / folder), "--quiet"]
        subprocess.run([*score, "--workers", "0"], env=env, cwd=REPO, check=True, capture_output=True)
    app = REPO / "app" / "streamlit_app.py"
    with web.streamlit_server(app, env, cwd=REPO) as url, web.chromium(tmp / "profile", (1400, 1900)) as drv:
        drv.get(url)
        web.wait_for(drv, '[data-testid="stFileUploaderDropzoneInput"]').send_keys(str(RUN))
        # the run is one of the datasets: the upload selects that library entry in the sidebar
        web.wait_for(drv, '[data-testid="stSidebar"]', text=RUN.name, limit_s=90)
        web.settle(drv)
        web.open_page(drv, "Mission", limit_s=90)
        web.wait_for(drv, ".st-key-table6 [data-testid='stMetricValue']", limit_s=90)
        web.wait_drawn(drv, "Mission", charts=2)
        drv.save_screenshot(str(REPO / "docs" / "dashboard-mission.png"))
        web.open_page(drv, "Replay", limit_s=90)
        web.set_number(drv, "planning distance p (m)", "5")
        web.click_button(drv, "Re-run with these settings", exact=False)
        web.wait_for(drv, '[data-testid="stMain"]', text="DIVERGED", limit_s=90)
        web.wait_drawn(drv, "Replay", charts=1)
        drv.save_screenshot(str(REPO / "docs" / "dashboard-replay.png"))
        web.open_page(drv, "Campaign", limit_s=90)
        web.wait_for(drv, '[data-testid="stMain"]', text="Scoreboard: pool-campaign", limit_s=90)
        web.wait_drawn(drv, "Campaign", charts=1)
        drv.save_screenshot(str(REPO / "docs" / "dashboard-campaign.png"))
    print("wrote docs/dashboard-mission.png, docs/dashboard-replay.png, docs/dashboard-campaign.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
