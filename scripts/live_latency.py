"""The heading node's latency live, ROS 1 beside ROS 2: compass reading in -> thrust command out.

Usage: .venv/bin/python scripts/live_latency.py [--scenario NAME] [--duration S]

Runs ``uuvlab live-test`` once per ROS version (paper-case-1, 60 s by default) and
prints, side by side, the p50, p99 and max of the wall time from the vehicle
publishing each compass reading to it holding the command that answers it
(``command_latency_s`` of the vehicle's summary: the node's own work and the
transport both ways), with the run's loop time. Wall time on a shared machine:
the figures include whatever the neighbours take.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any


def _uuvlab() -> str:
    here = Path(sys.executable).parent / "uuvlab"
    return str(here) if here.exists() else "uuvlab"


def one_run(ros: int, scenario: str, duration_s: float, folder: Path) -> dict[str, Any]:
    """The vehicle summary of one live-test on ``ros`` (1 or 2)."""
    out = folder / ("live.bag" if ros == 1 else "live2")
    summary = folder / f"summary-{ros}.json"
    argv = [_uuvlab(), "live-test", "--ros", str(ros), "--scenario", scenario, "--duration", repr(duration_s)]
    done = subprocess.run([*argv, "--out", str(out), "--json", str(summary)], capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"ROS {ros} live-test failed: {(done.stderr.strip().splitlines() or ['?'])[-1]}")
    vehicle: dict[str, Any] = json.loads(summary.read_text(encoding="utf-8"))["vehicle"]
    return vehicle


def main(argv: Sequence[str] | None = None) -> int:
    """Run both, print the table."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    p.add_argument("--scenario", default="paper-case-1")
    p.add_argument("--duration", type=float, default=60.0, help="simulated seconds (default 60)")
    args = p.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory(prefix="live-latency-") as tmp:
        for ros in (1, 2):
            v = one_run(ros, args.scenario, args.duration, Path(tmp))
            lat = v["command_latency_s"]
            rows.append((ros, lat["n"], lat["p50"] * 1e3, lat["p99"] * 1e3, lat["max"] * 1e3, v["wall_s"]))
    print(f"{args.scenario}, {args.duration:g} s simulated: compass reading in -> thrust command out (wall ms)")
    print(f"{'ROS':>4} {'commands':>9} {'p50 ms':>8} {'p99 ms':>8} {'max ms':>8} {'loop s':>7}")
    for ros, n, p50, p99, mx, wall in rows:
        print(f"{ros:>4} {n:>9} {p50:>8.2f} {p99:>8.2f} {mx:>8.2f} {wall:>7.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
