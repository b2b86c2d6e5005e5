"""Issue 22's gate under load: the fault live-test, K times, beside N CPU hogs.

Usage: .venv/bin/python scripts/live_under_load.py [--hogs N] [--runs K] [--keep DIR] [--ros 1|2]

Starts N CPU hogs (``python3 -c 'while True: pass'``, default 2), then runs the
fault live-test of ``tests/live/test_live_faults.py`` K times (default 20)::

    uuvlab live-test --scenario paper-case-1 --duration 18 --out f.bag \\
        --probe-silence bow_left,stern_left@3:6 \\
        --probe-silence bow_right,stern_right,bow_left@8:11 \\
        --compass-silence 13:15 --command-timeout 0.5 --check

and prints, per run, the verdict of the replay by causal links (``--check``'s
"replay (causal links)" line), then ``ROS v: IDENTICAL n/K under H hogs``. The hogs are
killed at the end whatever happens (by their own PIDs). Exit status 0 only when
every run replayed IDENTICAL. With ``--keep DIR`` the bags (and the processes'
logs of a failed run) are kept there; otherwise they go with a temporary folder.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

HOG = ("python3", "-c", "while True: pass")
FAULTS = (
    "--scenario",
    "paper-case-1",
    "--duration",
    "18",
    "--probe-silence",
    "bow_left,stern_left@3:6",
    "--probe-silence",
    "bow_right,stern_right,bow_left@8:11",
    "--compass-silence",
    "13:15",
    "--command-timeout",
    "0.5",
    "--check",
)
_VERDICT = re.compile(r"replay \(causal links\): (\w+)")
_COMMANDS = re.compile(r"\d+ commands \(\d+ missed, \d+ late\)")


def _uuvlab() -> str:
    """The ``uuvlab`` entry point beside this interpreter (the repository's .venv)."""
    here = Path(sys.executable).parent / "uuvlab"
    return str(here) if here.exists() else "uuvlab"


def one_run(index: int, folder: Path, keep: bool, ros: int = 1) -> tuple[str, str]:
    """One fault live-test with --check: (the causal-links verdict or what went wrong, the first divergence line)."""
    bag = folder / (f"faults-{index:02d}.bag" if ros == 1 else f"faults-{index:02d}")  # ROS 2: a rosbag2 folder
    argv = [_uuvlab(), "live-test", "--ros", str(ros), "--out", str(bag), *FAULTS]
    if keep:
        argv += ["--keep-logs", str(folder / f"logs-{index:02d}")]
        (folder / f"logs-{index:02d}").mkdir(exist_ok=True)
    done = subprocess.run(argv, capture_output=True, text=True, check=False)
    found = _VERDICT.search(done.stdout)
    if found is None:
        tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
        return f"NO VERDICT (exit {done.returncode})", tail
    verdict = found.group(1)
    commands = _COMMANDS.search(done.stdout)
    detail = commands.group(0) if commands else ""
    if verdict != "IDENTICAL":
        replayed = subprocess.run([_uuvlab(), "replay", str(bag)], capture_output=True, text=True, check=False)
        lines = [ln for ln in replayed.stdout.splitlines() if "->" in ln]
        detail += ("; " + " ".join(lines[0].split())) if lines else ""
    if not keep:
        if bag.is_dir():
            shutil.rmtree(bag)
        else:
            bag.unlink(missing_ok=True)
    return verdict, detail


def _terminate(signum: int, frame: object) -> None:
    # SIGTERM / SIGHUP would otherwise end us before the finally that kills the hogs.
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Start the hogs, run the fault live-test ``--runs`` times, print the figure; the hogs always die."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    p.add_argument("--hogs", type=int, default=2, help="CPU hogs beside the runs (default 2)")
    p.add_argument("--runs", type=int, default=20, help="live-test runs (default 20)")
    p.add_argument("--keep", metavar="DIR", help="keep the bags (and logs) in DIR")
    p.add_argument("--ros", type=int, choices=(1, 2), default=1, help="ROS version of the live-test (default 1)")
    args = p.parse_args(argv)
    hogs: list[subprocess.Popen[bytes]] = []
    identical = 0
    started = time.monotonic()
    signal.signal(signal.SIGTERM, _terminate)
    signal.signal(signal.SIGHUP, _terminate)
    try:
        for _ in range(args.hogs):
            hogs.append(subprocess.Popen(HOG, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL))
        with tempfile.TemporaryDirectory(prefix="live-under-load-") as tmp:
            folder = Path(args.keep) if args.keep else Path(tmp)
            folder.mkdir(parents=True, exist_ok=True)
            for k in range(1, args.runs + 1):
                t = time.monotonic()
                verdict, detail = one_run(k, folder, bool(args.keep), args.ros)
                identical += verdict == "IDENTICAL"
                extra = f"  {detail}" if detail else ""
                print(f"run {k:2d}/{args.runs}: {verdict} ({time.monotonic() - t:.1f} s){extra}", flush=True)
    finally:
        for hog in hogs:
            hog.kill()
        for hog in hogs:
            hog.wait()
    print(
        f"ROS {args.ros}: IDENTICAL {identical}/{args.runs} under {args.hogs} hogs ({time.monotonic() - started:.0f} s)"
    )
    return 0 if identical == args.runs else 1


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    sys.exit(main())
