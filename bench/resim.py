"""Closed-loop re-simulation of a one-hour mission, as a multiple of replay() of the same log.

Target (issue 13): ``resim`` <= 4x ``replay``. Both are timed on the same log in the
same run, alternated (best of ``--rounds``), in wall seconds and in CPU seconds of this
process (on a shared machine the CPU figure is the one that means something). ``resim``
here is the what-if ``pid.kp=0.8`` in the log's recorded scenario world: the baseline
and the what-if simulated, each built into a log and scored, the recording scored, and
the baseline compared with the recording (credibility). The parts of one resim are
printed too, and the verdict (EXACT) checked.

    .venv/bin/python bench/resim.py [--hours 1] [--scenario pool-case-1] [--rounds 2] [--sweep 10 --workers 2]

``--sweep N`` times instead a campaign sweep (``uuvlab.campaign.sweep.resim_sweep``) of N
settings of pid.kp over the one log on ``--workers`` processes (issue 13: 10 settings of a
one-hour log on 2 workers in under 2 minutes), wall clock and this machine's load.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any


def timed(fn: Callable[[], Any]) -> tuple[float, float, Any]:
    """(wall s, CPU s, result) of one call."""
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - w, time.process_time() - c, out


def parts(log: Any) -> None:
    """Where one resim's time goes (CPU s)."""
    from uuvlab.metrics import score_run
    from uuvlab.resim.credibility import judge
    from uuvlab.resim.memlog import log_of_run
    from uuvlab.resim.world import world_of
    from uuvlab.sim.runner import simulate

    sc = world_of(log, "auto", "bench").scenario
    cfg = log.controller_config()
    _w, sim_c, run = timed(lambda: simulate(sc, config=cfg))
    _w, mem_c, mem = timed(lambda: log_of_run(run, "baseline"))
    _w, score_c, s = timed(lambda: score_run(mem))
    _w, judge_c, _ = timed(lambda: judge(log, mem, s.figures, s.figures))
    print(
        f"  one run's parts (CPU s): simulate {sim_c:.2f}, columns -> log {mem_c:.2f}, "
        f"score_run {score_c:.2f}, credibility compare {judge_c:.2f}"
    )


def sweep(path: Path, settings: int, workers: int) -> None:
    """Wall time of a sweep of ``settings`` values of pid.kp over one log, on ``workers`` processes."""
    import os

    from uuvlab.campaign.store import ResultStore
    from uuvlab.campaign.sweep import resim_sweep

    grid = {"pid.kp": [0.4 + 0.4 * i / max(1, settings - 1) for i in range(settings)]}
    with ResultStore(path.parent / "sweep.duckdb") as store:
        w, _c, result = timed(lambda: resim_sweep([str(path)], grid, store=store, workers=workers))
    load = os.getloadavg()[0]
    print(f"  sweep of {settings} settings on {workers} workers: {w:6.1f} s wall (target < 120 s); load {load:.1f}")
    print(f"  best by std_deviation_deg: {result.best['setting'] if result.best else None}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=1.0)
    ap.add_argument("--scenario", default="pool-case-1")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--sweep", type=int, default=0, metavar="N", help="time a sweep of N settings instead")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()

    from uuvlab.logs import open_log
    from uuvlab.logs.writers import write_log
    from uuvlab.replay import replay
    from uuvlab.resim import resim
    from uuvlab.sim.runner import simulate
    from uuvlab.sim.scenarios import get_scenario

    with tempfile.TemporaryDirectory() as tmp:
        run = simulate(get_scenario(args.scenario), duration_s=args.hours * 3600.0)
        path = write_log(run.records, Path(tmp) / "hour.mcap", "mcap")
        log = open_log(path, cache=False)
        del run
        print(f"{args.scenario}, {args.hours:g} h, {log.meta.message_count} messages")
        if args.sweep:
            sweep(path, args.sweep, args.workers)
            return
        best: dict[str, list[float]] = {"replay": [1e18, 1e18], "resim": [1e18, 1e18]}
        verdict = ""
        for _ in range(args.rounds):
            w, c, _r = timed(lambda: replay(log))
            best["replay"] = [min(best["replay"][0], w), min(best["replay"][1], c)]
            w, c, res = timed(lambda: resim(log, {"pid.kp": 0.8}))
            best["resim"] = [min(best["resim"][0], w), min(best["resim"][1], c)]
            verdict = res.credibility.verdict
        (rw, rc), (sw, scpu) = best["replay"], best["resim"]
        print(f"  replay(): {rw:6.1f} s wall, {rc:6.1f} s CPU")
        print(f"  resim(pid.kp=0.8): {sw:6.1f} s wall, {scpu:6.1f} s CPU; credibility {verdict}")
        print(f"  resim / replay: {sw / rw:.1f}x wall, {scpu / rc:.1f}x CPU (target <= 4x)")
        parts(log)
        if verdict != "EXACT":
            raise SystemExit("the baseline did not reproduce the recording")


if __name__ == "__main__":
    main()
