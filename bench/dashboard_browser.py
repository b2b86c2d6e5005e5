"""Dashboard speed where the user sits: navigation -> every chart drawn, in headless Chromium.

Starts the real server (``streamlit run app/streamlit_app.py``, uuvlab.devtools.browser)
over a fresh workspace holding a one-hour pool-case-1 log (made once by bench/dashboard.py's
``make_log``; ``--keep`` reuses it) and a results database with 100 scored runs (the 16
dataset runs scored once, then copied under 100 run keys). Each page is opened once to
warm the caches, then timed ``--repeat`` times from ``driver.get(url)`` to the moment the
page's script run is over and every ``.js-plotly-plot`` has drawn all its traces (SVG trace
groups for SVG traces, the WebGL canvas for ``*gl`` traces). Beside each: the server-side
time of the same page in Streamlit's AppTest (a rerun of the page, cached), median too.
The browser's console is read (``goog:loggingPrefs``) and "Too many active WebGL contexts"
lines are counted per page.

    .venv/bin/python bench/dashboard_browser.py [--keep DIR] [--repeat 5] [--pages mission,replay]

Targets (issue 17): Mission and Replay < 2 s on the cached one-hour log, Campaign < 2 s with
100 scored runs, and no WebGL context warnings.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

APP = REPO / "app" / "streamlit_app.py"
#: page title -> (URL path, AppTest page file, target seconds or None, Plotly charts the page draws at least)
PAGES: dict[str, tuple[str, str, float | None, int]] = {
    "Mission": ("mission", "views/mission.py", 2.0, 2),
    "Replay": ("replay", "views/replay.py", 2.0, 1),
    "Campaign": ("campaign", "views/campaign.py", 2.0, 1),
    "Logs": ("", "views/logs.py", None, 0),
}
CAMPAIGN = "bench-100"
WEBGL_WARNING = "Too many active WebGL contexts"


def hundred_runs(db: Path, scratch: Path) -> None:
    """A results database with campaign ``bench-100``: the datasets' 16 runs scored, copied to 100 keys."""
    import duckdb

    from uuvlab.campaign.plan import plan_campaign
    from uuvlab.campaign.runner import run_campaign
    from uuvlab.campaign.store import ResultStore

    if db.exists():
        return
    src = scratch / "datasets.duckdb"
    with ResultStore(src) as store:
        for folder in sorted((REPO / "datasets").iterdir()):
            if folder.is_dir():
                run_campaign(plan_campaign([str(folder)]), store, workers=0, progress=False)
    part = scratch / "hundred.duckdb"  # renamed into place once complete
    with ResultStore(part):
        pass  # the schema
    con = duckdb.connect(str(part))
    con.execute(f"ATTACH '{src}' AS src (READ_ONLY)")
    n = con.execute("SELECT count(*) FROM src.runs").fetchall()[0][0]
    copies = -(-100 // n)
    con.execute(
        "INSERT INTO runs SELECT * EXCLUDE (i) REPLACE (? AS campaign, printf('%03d-', row_number() OVER ())"
        " || run_key AS run_key) FROM src.runs, range(?) r(i)",
        [CAMPAIGN, copies],
    )
    con.execute("DELETE FROM runs WHERE campaign = ? AND CAST(substr(run_key, 1, 3) AS INT) > 100", [CAMPAIGN])
    got = con.execute("SELECT count(*) FROM runs WHERE campaign = ?", [CAMPAIGN]).fetchall()[0][0]
    con.close()
    assert got == 100, got
    part.replace(db)


def show_campaign(drv: Any) -> None:
    """On the Campaign page: the database's campaign ``bench-100`` (once per session: the page keeps it)."""
    from uuvlab.devtools import browser as web

    web.settle(drv)
    if "Scoreboard: " + CAMPAIGN in web.main_text(drv):
        return
    labels = drv.find_elements("css selector", '[data-testid="stRadio"] label')
    next(lb for lb in labels if lb.text.strip() == "A campaign already in the database").click()
    web.wait_for(drv, '[data-testid="stMain"]', text="Scoreboard: " + CAMPAIGN, limit_s=120)


def browser_times(url: str, profile: Path, pages: list[str], repeat: int) -> dict[str, tuple[list[float], int, int]]:
    """Per page: the timed visits (s), the charts on it and the WebGL warnings logged meanwhile.

    A visit is what a user does: a click on the page's sidebar link, from another page of
    the same session (Logs, or Mission for Logs itself), up to every chart drawn.
    """
    from uuvlab.devtools import browser as web

    out: dict[str, tuple[list[float], int, int]] = {}
    with web.chromium(profile, (1400, 1000)) as drv:
        drv.get(url)
        web.wait_drawn(drv, "Logs")
        for title in pages:
            away = "Mission" if title == "Logs" else "Logs"
            times = []
            for k in range(repeat + 1):  # the first visit warms the server's caches: not counted
                t0 = time.perf_counter()
                web.nav_link(drv, title).click()
                web.wait_drawn(drv, title, charts=PAGES[title][3] if k else 0)
                if title == "Campaign" and not k:
                    show_campaign(drv)
                if k:
                    times.append(time.perf_counter() - t0)
                    print(f"  {title}: {times[-1]:.2f} s", flush=True)
                web.nav_link(drv, away).click()
                web.wait_drawn(drv, away)
            web.nav_link(drv, title).click()
            web.wait_drawn(drv, title, charts=PAGES[title][3])
            charts = len(drv.find_elements("css selector", ".js-plotly-plot"))
            warnings = sum(WEBGL_WARNING in line for line in web.console_lines(drv))
            out[title] = (times, charts, warnings)
    return out


def apptest_times(pages: list[str], sha: str, repeat: int) -> dict[str, float]:
    """Per page: the median server-side rerun time in AppTest (caches warm)."""
    from streamlit.testing.v1 import AppTest

    out = {}
    for title in pages:
        at = AppTest.from_file(str(APP), default_timeout=600)
        at.run()
        at.sidebar.selectbox(key="log_sha").set_value(sha).run()
        at.switch_page(PAGES[title][1]).run()
        if title == "Campaign":
            at.radio(key="camp_mode").set_value("A campaign already in the database").run()
            at.multiselect(key="camp_pick").set_value([CAMPAIGN]).run()
        assert not at.exception, at.exception
        times = []
        for _ in range(repeat):
            t = time.perf_counter()
            at.run()
            times.append(time.perf_counter() - t)
        out[title] = statistics.median(times)
    return out


def main() -> int:
    """Time every page in Chromium and in AppTest; 0 when every target is met."""
    from dashboard import make_log

    from uuvlab.devtools import browser as web
    from uuvlab.workspace import Workspace

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keep", type=Path, help="folder to keep the one-hour log and the 100-run database in")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--pages", default="Mission,Replay,Campaign,Logs")
    args = parser.parse_args()
    pages = [p.strip().capitalize() for p in args.pages.split(",")]

    tmp = Path(tempfile.mkdtemp(prefix="uuvlab-bench-browser-"))
    folder = args.keep or tmp
    folder.mkdir(parents=True, exist_ok=True)
    log_path = make_log(folder, 1.0)
    ws_root = tmp / "ws"
    hundred_runs(folder / "hundred.duckdb", tmp)
    ws = Workspace(ws_root)
    (ws_root / "uuvlab.duckdb").write_bytes((folder / "hundred.duckdb").read_bytes())
    entry = ws.register(log_path)
    env = dict(
        os.environ,
        UUVLAB_WORKSPACE=str(ws_root),
        UUVLAB_DATASETS=str(tmp / "no-datasets"),
        UUVLAB_CACHE_DIR=str(folder / "cache"),
    )
    os.environ.update(env)
    with (tmp / "streamlit.log").open("wb") as log, web.streamlit_server(APP, env, cwd=REPO, log=log) as url:
        shown = browser_times(url, tmp / "profile", pages, args.repeat)
    server = apptest_times(pages, entry.sha256, args.repeat)

    print(f"log: {log_path.name} (1 h, {log_path.stat().st_size / 1e6:.0f} MB); campaign {CAMPAIGN}: 100 runs")
    print(f"{'page':9} {'browser median':>15} {'max':>7} {'AppTest':>8} {'charts':>6} {'WebGL warnings':>15}  target")
    ok = True
    for title in pages:
        times, charts, warnings = shown[title]
        med = statistics.median(times)
        target = PAGES[title][2]
        met = (target is None or med < target) and warnings == 0
        ok &= met
        goal = f"< {target:g} s" if target is not None else "-"
        print(
            f"{title:9} {med:>13.2f} s {max(times):>5.2f} s {server[title]:>6.2f} s {charts:>6} {warnings:>15}  "
            f"{goal} {'met' if met else 'MISSED'}"
        )
    print("PASS" if ok else "MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
