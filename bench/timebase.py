"""The cost of the time-base step (``uuvlab.logs.ingest.timebase.align``) beside the ``open_log`` it is part of (issue 14).

The log: the simulator's ``paper-case-1`` scenario for ``--minutes`` (20 Hz
compass, 10 Hz sonar per probe, plan, control, thrusters, ground truth),
written as a ROS 2 mcap bag. Measured in this run, best of ``--repeat``:

- ``open_log(cache=False)``: the whole MissionLog, the step included (the baseline);
- ``align`` on its tables as read (every topic on the recorder's clock: the check only);
- ``align`` on the same tables with every header stamp moved to a simulated clock
  from 0 (the shift applied to every table, links included).

Target: the step costs under 5 % of ``open_log``.

    .venv/bin/python bench/timebase.py [--minutes 10] [--repeat 3]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from uuvlab.logs import open_log
from uuvlab.logs.ingest.timebase import align
from uuvlab.logs.writers import write_log
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario


def _best(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run"
        write_log(simulate(get_scenario("paper-case-1"), duration_s=args.minutes * 60).records, path, "ros2-mcap")
        log = open_log(path, cache=False)
        rows = sum(len(df) for df in log.tables.values())
        t_open = _best(lambda: open_log(path, cache=False), args.repeat)
    tables, m = log.tables, log.meta
    t_check = _best(lambda: align(tables, log.signal_map, m.start_ns, m.end_ns), args.repeat)
    sim = {n: df.assign(stamp_ns=df["stamp_ns"] - m.start_ns) for n, df in tables.items()}  # a sim clock from 0
    t_shift = _best(lambda: align(sim, log.signal_map, m.start_ns, m.end_ns), args.repeat)
    print(f"log: {args.minutes:g} min, {m.message_count} messages, {rows} table rows")
    print(f"open_log (baseline, the step included): {t_open:.3f} s")
    print(f"align, stamps on the log clock:  {t_check * 1000:7.1f} ms = {100 * t_check / t_open:.1f} % of open_log")
    print(f"align, every table shifted:      {t_shift * 1000:7.1f} ms = {100 * t_shift / t_open:.1f} % of open_log")
    print("target: < 5 % of open_log")


if __name__ == "__main__":
    main()
