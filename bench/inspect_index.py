"""``uuvlab inspect`` of a one-hour log answered from its index, wall time including interpreter start-up.

Per format, ``uuvlab inspect LOG`` run as a fresh process (what a user
types), median of ``--repeat``, beside the bare interpreter start-up
(``python -c pass``) measured in the same run, alternating; and the
``--verify`` inspect (every message read) once, for scale. Target (issue 15):
< 0.3 s wall where the log has an index (ROS 1 index, MCAP summary, rosbag2
metadata). The logs are bench/ingest.py's (``--workdir``, generated there
if missing).

    .venv/bin/python bench/inspect_index.py [--workdir DIR] [--repeat 10]
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

UUVLAB = Path(sys.executable).with_name("uuvlab")


def wall(cmd: list[str]) -> tuple[float, float]:
    """Wall and CPU (user + system) seconds of one run of ``cmd`` (output discarded; a failure stops the bench).

    The CPU figure is the child's own (``RUSAGE_CHILDREN``): on a shared machine the wall
    clock of a process this short measures the scheduler as much as the process.
    """
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    w = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return w, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workdir", type=Path, default=Path(tempfile.gettempdir()) / "uuvlab-bench-ingest")
    ap.add_argument("--hours", type=float, default=1.0)
    ap.add_argument("--repeat", type=int, default=10)
    args = ap.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from ingest import FLOOR_FORMATS, make_logs

    args.workdir.mkdir(parents=True, exist_ok=True)
    paths = make_logs(args.workdir, args.hours)
    print(
        f"{'format':<13} {'python -c pass s':>16} {'(cpu)':>6} {'inspect s':>9} {'(cpu)':>6} "
        f"{'inspect --verify s':>18} {'(cpu)':>6}"
    )
    for fmt in FLOOR_FORMATS:
        path = paths[fmt]
        bare, inspect = [], []
        for _ in range(args.repeat):
            bare.append(wall([sys.executable, "-c", "pass"]))
            inspect.append(wall([str(UUVLAB), "inspect", str(path)]))
        vw, vc = wall([str(UUVLAB), "inspect", str(path), "--verify", "--no-cache"])
        bw, bc = (statistics.median(x) for x in zip(*bare))
        iw, ic = (statistics.median(x) for x in zip(*inspect))
        print(
            f"{fmt:<13} {bw:>16.3f} {bc:>6.3f} {iw:>9.3f} {ic:>6.3f} {vw:>18.3f} {vc:>6.2f}  "
            f"{'OK' if iw < 0.3 else 'MISSED'}",
            flush=True,
        )
    print(
        "(median of --repeat fresh processes, alternating; cpu = the child's user + system seconds; "
        "target: inspect < 0.3 s wall where an index exists)"
    )


if __name__ == "__main__":
    main()
