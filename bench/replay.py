"""Replay throughput on a one-hour mission log.

Targets (issue 5): replay within 1.5x of the floor and above 100,000 events
per second. The floor, measured in the same run: a bare loop of
HeadingController calls over pre-built events (no ordering, no output
tables, no comparison). The replay loop is ``uuvlab.replay.rerun``: building
the events from the log's tables in causal-link order, the loop, and the
re-run output tables. The comparison with the recorded outputs
(``replay`` = ``rerun`` + ``compare``) is timed and printed beside it. The
read (``open_log``) is timed and reported separately.

    .venv/bin/python bench/replay.py [--hours 1]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from _timing import best_of  # bench/ is on sys.path when a benchmark runs as a script


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=1.0)
    args = ap.parse_args()

    from uuvlab.logs import open_log
    from uuvlab.logs.writers import write_log
    from uuvlab.onboard import HeadingController
    from uuvlab.replay import compare, replay, rerun
    from uuvlab.replay.events import HEADING, RANGE, build_events
    from uuvlab.sim.runner import simulate
    from uuvlab.sim.scenarios import get_scenario

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run = simulate(get_scenario("paper-case-1"), duration_s=args.hours * 3600.0)
        path = write_log(run.records, Path(tmp) / "hour.mcap", "mcap")
        print(
            f"generated {len(run.records)} messages ({args.hours:g} h, paper-case-1) in {time.perf_counter() - t0:.1f} s"
        )
        read_s, log = best_of(1, lambda: open_log(path, cache=False))
        print(f"read (open_log, no cache): {read_s:.2f} s  (reported separately, not in the replay figure)")

        config = log.controller_config()
        stream = build_events(log)
        events = stream.events
        n = len(events)

        def floor() -> None:
            ctl = HeadingController(config)
            on_range, on_heading, on_target = ctl.on_range, ctl.on_heading, ctl.on_target
            for kind, stamp, probe, value, lo, hi, _src in events:
                if kind == RANGE:
                    on_range(stamp, probe, value, lo, hi)
                elif kind == HEADING:
                    on_heading(stamp, value)
                else:
                    on_target(stamp, value)

        floor_s, _ = best_of(5, floor)
        order_s, _ = best_of(5, lambda: build_events(log))
        loop_s, run = best_of(5, lambda: rerun(log))
        compare_s, result = best_of(5, lambda: compare(log, run))
        total_s, _ = best_of(3, lambda: replay(log))
        assert result.verdict == "IDENTICAL", result.verdict
        print(f"events: {n} ({stream.order} order)")
        print(f"floor (bare controller loop over pre-built events):   {floor_s:.3f} s = {n / floor_s:>9,.0f} events/s")
        print(
            f"replay loop (rerun: ordering + loop + output tables): {loop_s:.3f} s = {n / loop_s:>9,.0f} events/s"
            f"  [event ordering alone {order_s:.3f} s]"
        )
        print(f"comparison with the recorded outputs (compare):       {compare_s:.3f} s")
        print(f"replay(log) = rerun + compare:                        {total_s:.3f} s = {n / total_s:>9,.0f} events/s")
        ratio = loop_s / floor_s
        print(
            f"replay loop / floor = {ratio:.2f}x (target <= 1.5x): {'MET' if ratio <= 1.5 else 'MISSED'}; "
            f"{n / loop_s:,.0f} events/s (target > 100,000): {'MET' if n / loop_s > 100_000 else 'MISSED'}; "
            f"with the comparison {total_s / floor_s:.2f}x, {n / total_s:,.0f} events/s"
        )


if __name__ == "__main__":
    main()
