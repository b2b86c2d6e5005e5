"""Dashboard responsiveness on a one-hour log: selection to full Mission render, and figure JSON size.

Makes (once) a one-hour pool-case-1 simulation as MCAP, opens the dashboard
in Streamlit's AppTest with a fresh workspace, reads the log once (so it is
cached, as the issue asks), then times selecting it in the sidebar while the
Mission page is open, up to the page's complete render (Table 6 card and
every figure), and sums the size of the Plotly figure JSON the page sends.

    .venv/bin/python bench/dashboard.py [--hours 1] [--keep DIR] [--repeat 5]

Target (issue 7): under 2 s and under 2 MB for the whole page.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from streamlit.testing.v1 import AppTest

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


def make_log(folder: Path, hours: float) -> Path:
    """A long closed-loop run written by the simulator (kept between runs when --keep is given)."""
    path = folder / f"pool-case-1-{hours:g}h.mcap"
    if path.exists():
        return path
    from uuvlab.logs.writers import write_log
    from uuvlab.sim.runner import simulate
    from uuvlab.sim.scenarios import get_scenario

    t0 = time.perf_counter()
    run = simulate(get_scenario("pool-case-1"), duration_s=hours * 3600.0)
    write_log(run.records, path, "mcap")
    print(f"made {path.name} ({path.stat().st_size / 1e6:.0f} MB) in {time.perf_counter() - t0:.0f} s")
    return path


def page_json_bytes(at: AppTest) -> int:
    """Bytes of every Plotly figure spec on the page (what the browser receives for the plots)."""
    return sum(len(c.proto.spec.encode()) for c in at.get("plotly_chart"))


def reselect_times(at: AppTest, other: str, big: str, repeat: int) -> list[float]:
    """Seconds from selecting the cached log ``big`` (after ``other``) to its full Mission render, ``repeat`` times."""
    times = []
    for _ in range(repeat):
        at.sidebar.selectbox(key="log_sha").set_value(other).run()
        t = time.perf_counter()
        at.sidebar.selectbox(key="log_sha").set_value(big).run()
        times.append(time.perf_counter() - t)
        assert not at.exception, at.exception
        assert len(at.get("plotly_chart")) == 2 and any(m.label == "std e (deg)" for m in at.metric)
    return times


def main() -> int:
    """Time the cached selection -> full Mission render; 0 when within the issue's targets."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=1.0)
    parser.add_argument("--keep", type=Path, help="folder to keep the generated log in (reused next time)")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()

    tmp = Path(tempfile.mkdtemp(prefix="uuvlab-bench-dash-"))
    folder = args.keep or tmp
    folder.mkdir(parents=True, exist_ok=True)
    log_path = make_log(folder, args.hours)
    small = REPO / "datasets" / "paper" / "case-1.bag"
    os.environ["UUVLAB_WORKSPACE"] = str(tmp / "ws")
    os.environ["UUVLAB_DATASETS"] = str(tmp / "no-datasets")
    os.environ.setdefault("UUVLAB_CACHE_DIR", str(folder / "cache"))

    from streamlit.testing.v1 import AppTest

    from uuvlab.workspace import Workspace

    ws = Workspace(tmp / "ws")
    big, other = ws.register(log_path), ws.register(small)

    at = AppTest.from_file(str(REPO / "app" / "streamlit_app.py"), default_timeout=600)
    t0 = time.perf_counter()
    at.run()
    at.sidebar.selectbox(key="log_sha").set_value(big.sha256).run()  # the Logs page reads it: now cached
    read_s = time.perf_counter() - t0
    at.switch_page("views/mission.py").run()  # the first Mission render also scores the run (then cached)
    assert not at.exception, at.exception
    first_s = time.perf_counter() - t0

    times = reselect_times(at, other.sha256, big.sha256, args.repeat)
    size = page_json_bytes(at)
    at.slider[0].set_value((1000.0, 1100.0)).run()
    zoom = page_json_bytes(at)

    print(f"log: {log_path.name}, {args.hours:g} h, {log_path.stat().st_size / 1e6:.0f} MB")
    print(
        f"first selection on the Logs page (reads the log): {read_s:.2f} s; first Mission render (scores it): "
        f"{first_s - read_s:.2f} s"
    )
    print(
        f"select the cached log -> full Mission render: median {statistics.median(times):.2f} s, "
        f"max {max(times):.2f} s over {len(times)}  (target < 2 s)"
    )
    print(
        f"figure JSON of the Mission page: {size / 1e6:.2f} MB whole run, {zoom / 1e6:.2f} MB for a 100 s window "
        "(target < 2 MB)"
    )
    ok = max(times) < 2.0 and size < 2e6
    print("PASS" if ok else "MISSED")
    ok = compare_bench(folder, args.hours, args.repeat) and ok
    return 0 if ok else 1


#: Runs overlaid on the Compare page by ``compare_bench`` (issue 16: ten one-hour runs, < 2 s, < 2 MB).
COMPARE_RUNS = 10


def make_compare_logs(folder: Path, hours: float, n: int = COMPARE_RUNS) -> list[Path]:
    """``n`` long pool-case-1 runs, each with its own seed and start offset (made once, kept with --keep)."""
    import dataclasses

    from uuvlab.logs.writers import write_log
    from uuvlab.sim.runner import simulate
    from uuvlab.sim.scenarios import get_scenario

    paths = [folder / f"compare-{k:02d}-{hours:g}h.mcap" for k in range(n)]
    for k, path in enumerate(paths):
        if path.exists():
            continue
        t0 = time.perf_counter()
        scenario = dataclasses.replace(get_scenario("pool-case-1"), seed=1000 + k, start_offset_m=-1.0 + 0.2 * k)
        write_log(simulate(scenario, duration_s=hours * 3600.0).records, path, "mcap")
        print(f"made {path.name} ({path.stat().st_size / 1e6:.0f} MB) in {time.perf_counter() - t0:.0f} s")
    return paths


def compare_bench(folder: Path, hours: float, repeat: int) -> bool:
    """Ten overlaid long runs on the Compare page: cached runs -> full render (each alignment switch), JSON size.

    The ten logs are read and scored once (the first selection); then each mode is drawn once (its axes are
    cached), and the switches between two modes are timed, up to the page's complete render.
    """
    from streamlit.testing.v1 import AppTest

    from uuvlab.workspace import Workspace

    paths = make_compare_logs(folder, hours)
    ws = Workspace(os.environ["UUVLAB_WORKSPACE"])
    shas = [ws.register(p).sha256 for p in paths]
    at = AppTest.from_file(str(REPO / "app" / "streamlit_app.py"), default_timeout=1800)
    at.run()
    at.switch_page("views/compare.py").run()
    t0 = time.perf_counter()
    at.multiselect(key="cmp_runs").set_value(shas).run()
    first_s = time.perf_counter() - t0
    for mode in ("arrival", "station", "event", "time"):
        at.radio(key="cmp_align").set_value(mode).run()
    times = []
    for _ in range(repeat):
        for mode in ("arrival", "time"):
            t = time.perf_counter()
            at.radio(key="cmp_align").set_value(mode).run()
            times.append(time.perf_counter() - t)
            assert not at.exception, at.exception
            assert len(at.get("plotly_chart")) == 1 and len(at.dataframe) >= 1
    size = page_json_bytes(at)
    print(f"compare: {len(paths)} runs of {hours:g} h ({sum(p.stat().st_size for p in paths) / 1e6:.0f} MB)")
    print(f"first selection of the {len(paths)} runs (reads and scores each): {first_s:.2f} s")
    print(
        f"switch the alignment of {len(paths)} cached runs -> full Compare render: median "
        f"{statistics.median(times):.2f} s, max {max(times):.2f} s over {len(times)}  (target < 2 s)"
    )
    print(f"figure JSON of the Compare page, {len(paths)} runs overlaid: {size / 1e6:.2f} MB  (target < 2 MB)")
    ok = max(times) < 2.0 and size < 2e6
    print("compare: PASS" if ok else "compare: MISSED")
    return ok


if __name__ == "__main__":
    sys.exit(main())
