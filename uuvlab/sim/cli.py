"""The ``uuvlab simulate`` verb (registered in ``uuvlab.cli``).

``uuvlab simulate --list`` prints the scenarios, one a line;
``uuvlab simulate --scenario NAME --format FMT --out PATH`` runs one and writes
its log. An unknown scenario or an existing ``--out`` is a one-line error
(exit 2); nothing is ever overwritten.
"""

from __future__ import annotations

import argparse
import sys
from typing import TextIO

from uuvlab.cliargs import Subparsers
from uuvlab.errors import UsageError

#: The formats offered on the command line (the writers' names).
CLI_FORMATS = ("ros1", "ros2-mcap", "ros2-sqlite3", "mcap", "mcap-ros1")


def print_scenarios(out: TextIO) -> None:
    """One line per scenario: name and what it is."""
    from uuvlab.sim.scenarios import SCENARIOS

    width = max(len(name) for name in SCENARIOS)
    for name, sc in SCENARIOS.items():
        print(f"{name:<{width}}  {sc.description}", file=out)


def _cmd_simulate(args: argparse.Namespace) -> int:
    if args.list:
        print_scenarios(sys.stdout)
        return 0
    if not args.scenario or not args.format or not args.out:
        raise UsageError("give --list, or all of --scenario NAME --format FMT --out PATH")
    from pathlib import Path

    from uuvlab.logs.errors import OutputExistsError
    from uuvlab.logs.writers import write_log
    from uuvlab.sim.runner import simulate
    from uuvlab.sim.scenarios import get_scenario

    out = Path(args.out)
    scenario = get_scenario(args.scenario)
    if out.exists() or out.is_symlink():
        # Checked before the run too, so a long simulation is not wasted.
        raise OutputExistsError(out, "exists already; uuvlab never overwrites (choose another --out)")
    scenario = scenario.with_options(
        seed=args.seed, duration_s=args.duration, compass_rate_hz=args.compass_rate, sonar_rate_hz=args.sonar_rate
    )
    run = simulate(scenario)
    write_log(run.records, out, args.format, compression=args.compression)
    print(
        f"{out}: {scenario.name}, {len(run.records)} messages, {scenario.duration_s:g} s, seed {scenario.seed}, "
        f"format {args.format}"
    )
    return 0


def register(sub: Subparsers) -> None:
    """Add the ``simulate`` verb."""
    p = sub.add_parser("simulate", help="run a simulated tunnel mission through the onboard controller and log it")
    p.add_argument("--list", action="store_true", help="list the scenarios and exit")
    p.add_argument("--scenario", metavar="NAME", help="scenario name (see --list)")
    p.add_argument("--format", choices=CLI_FORMATS, help="log format to write")
    p.add_argument("--out", metavar="PATH", help="output bag file, bag directory (ros2-*) or MCAP file; must not exist")
    p.add_argument("--seed", type=int, help="random seed (default: the scenario's)")
    p.add_argument("--duration", type=float, metavar="S", help="run length in seconds (default: the scenario's)")
    p.add_argument("--compass-rate", type=float, metavar="HZ", help="compass rate, 10-50 Hz")
    p.add_argument("--sonar-rate", type=float, metavar="HZ", help="sonar frame rate, Hz")
    p.add_argument("--compression", help="compression the format offers (e.g. lz4, zstd); default none")
    p.set_defaults(handler=_cmd_simulate)
