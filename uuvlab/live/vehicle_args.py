"""The vehicle node's command line: its options, the fault windows and the scenario they make.

Kept apart from the node so the options can be parsed and checked (and
tested) without rospy; ``uuvlab.live.run`` builds the same command line, and
``uuvlab live-test`` offers the same fault options (``add_fault_options``).
Light to import (no numpy): the CLI registers its verb from here.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from uuvlab.onboard import PROBES
from uuvlab.sim.errors import ScenarioError

if TYPE_CHECKING:
    from uuvlab.sim.scenarios import Scenario

#: A window of simulated time, (start s, end s); the end may be inf.
Window = tuple[float, float]
#: Probes silent over a window.
ProbeSilence = tuple[tuple[str, ...], Window]


def parse_window(text: str, what: str) -> Window:
    """``"20:35"`` -> (20.0, 35.0) seconds of simulated time (``"20"``: to the end); ScenarioError when malformed."""
    start, sep, end = text.partition(":")
    try:
        lo, hi = float(start), float(end) if sep else math.inf
    except ValueError:
        raise ScenarioError(f"{what} {text!r}: expected START:END in seconds, e.g. 20:35") from None
    if not (0 <= lo < hi):
        raise ScenarioError(f"{what} {text!r}: need 0 <= START < END")
    return lo, hi


def parse_probe_silence(text: str) -> ProbeSilence:
    """``"bow_left,stern_left@20:35"`` -> (("bow_left", "stern_left"), (20.0, 35.0))."""
    names, sep, window = text.partition("@")
    probes = tuple(p.strip() for p in names.split(",") if p.strip())
    if not sep or not probes:
        raise ScenarioError(f"--probe-silence {text!r}: expected PROBES@START:END, e.g. bow_left,stern_left@20:35")
    for p in probes:
        if p not in PROBES:
            raise ScenarioError(f"--probe-silence {text!r}: unknown probe {p!r}; expected {', '.join(PROBES)}")
    return probes, parse_window(window, "--probe-silence")


def add_fault_options(p: argparse.ArgumentParser) -> None:
    """The vehicle's faults and its thrust watchdog, as options (the node's and ``uuvlab live-test``'s)."""
    p.add_argument("--compass-silence", metavar="START:END", help="fault: no compass readings over this window (s)")
    p.add_argument(
        "--probe-silence",
        metavar="PROBES@START:END",
        action="append",
        default=[],
        help="fault: these probes (comma-separated) publish nothing over the window, e.g. "
        "bow_left,stern_left@20:40; repeatable",
    )
    p.add_argument(
        "--command-timeout",
        type=float,
        default=0.5,
        metavar="S",
        help="the vehicle zeroes thrust after this long without a command (simulated s, default 0.5)",
    )


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    """The node's options (ROS remappings already removed from ``argv``)."""
    p = argparse.ArgumentParser(prog="uuvlab-vehicle-node", description="The simulated vehicle as a ROS 1 node.")
    p.add_argument("--scenario", required=True)
    p.add_argument("--seed", type=int)
    p.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    add_fault_options(p)
    p.add_argument(
        "--reply-timeout",
        type=float,
        default=2.0,
        help="wall seconds at a time to wait for the node's answer to a compass reading or frame; the wait "
        "goes on while the heading node stays connected (default 2)",
    )
    p.add_argument(
        "--subscribers", type=int, default=1, help="wait until every sensor topic has this many subscribers (default 1)"
    )
    p.add_argument("--wait-param", help="then wait until this ROS parameter is true (set by uuvlab live-test)")
    p.add_argument("--start-timeout", type=float, default=60.0, help="wall seconds to wait for the others")
    p.add_argument("--summary", help="write the run's summary here (JSON) when done")
    return p.parse_args(list(argv))


def build_scenario(args: argparse.Namespace) -> tuple[Scenario, dict[str, Any]]:
    """The scenario with the command line's options, and the faults; ScenarioError when any is wrong."""
    from uuvlab.sim.scenarios import get_scenario

    sc = get_scenario(args.scenario).with_options(seed=args.seed, duration_s=args.duration)
    if not args.command_timeout > 0:
        raise ScenarioError("--command-timeout must be > 0")
    faults = {
        "compass_silence": parse_window(args.compass_silence, "--compass-silence") if args.compass_silence else None,
        "probe_silences": [parse_probe_silence(text) for text in args.probe_silence],
    }
    return sc, faults
