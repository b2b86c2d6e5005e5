"""Reading ArduSub logs: ``open_log`` against pymavlink's own pass over the same file (issue 14).

Per file (the two public ArduSub logs in tests/data/ardusub, or the files given),
best of ``--repeat`` in CPU seconds of this process (the machine is shared: wall
time would mostly measure the neighbours), alternated:

- baseline: pymavlink reading every message (DataFlash: ``DFReader_binary`` opened
  and ``recv_msg`` to the end; tlog: ``mavlogfile.recv_msg`` to the end), the floor
  of any reader built on it;
- ``open_log(cache=False)``: the whole MissionLog (every message type encoded as a
  topic, the contract topics derived, tables, checks, time base).

Prints messages/s of each and the ratio open_log / baseline.

    .venv/bin/python bench/ardupilot.py [--repeat 3] [FILE ...]
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEFAULT = [REPO / "tests" / "data" / "ardusub" / "small.BIN", REPO / "tests" / "data" / "ardusub" / "small.tlog"]


def _pymavlink_pass(path: Path) -> int:
    from pymavlink import DFReader, mavutil

    from uuvlab.logs.detect import DATAFLASH, detect

    if detect(path) == DATAFLASH:
        DFReader.print = lambda *a, **k: None
        r = DFReader.DFReader_binary(str(path))
        n = 0
        while r.recv_msg() is not None:
            n += 1
        return n
    f = mavutil.mavlogfile(str(path))
    n = 0
    while f.recv_msg() is not None:
        n += 1
    return n


def _open_log(path: Path) -> int:
    from uuvlab.logs import open_log

    return int(open_log(path, cache=False).meta.message_count)


def _cpu(fn: Callable[[Path], int], path: Path) -> tuple[float, int]:
    t = time.process_time()
    n = fn(path)
    return time.process_time() - t, n


def main() -> None:
    """Time both readers on each file and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", type=Path, default=DEFAULT)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} (2-core machine)")
    for path in args.files:
        _cpu(_open_log, path)  # warm imports, typestores
        base = best = float("inf")
        nb = no = 0
        for _ in range(args.repeat):
            tb, nb = _cpu(_pymavlink_pass, path)
            to, no = _cpu(_open_log, path)
            base, best = min(base, tb), min(best, to)
        print(
            f"{path.name}: pymavlink {nb} messages in {base:.3f} s CPU ({nb / base:,.0f}/s); "
            f"open_log {no} messages (with the contract topics) in {best:.3f} s ({nb / best:,.0f} log messages/s); "
            f"open_log / pymavlink = {best / base:.2f}x"
        )


if __name__ == "__main__":
    main()
