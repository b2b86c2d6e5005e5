"""``uuvlab replay``: re-run a log through the onboard package, CI-friendly exit codes.

Exit 0 for IDENTICAL or WITHIN_TOLERANCE (and NOTHING_TO_COMPARE, which it
says loudly), 1 for DIVERGED, 2 for a log that cannot be replayed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from uuvlab.atomic import write_json_atomic
from uuvlab.cliargs import (
    OutputGuard,
    Subparsers,
    add_set_argument,
    check_json_out,
    load_config_file,
    parse_overrides,
    parse_tolerances,
)
from uuvlab.errors import UsageError
from uuvlab.logs.detect import accepted_logs

if TYPE_CHECKING:  # the CLI registrar stays light: the result only for typing
    from .result import ReplayResult


def register(sub: Subparsers) -> None:
    """Add the ``replay`` verb."""
    p = sub.add_parser(
        "replay",
        help="re-run a log through the onboard controller and compare with the recorded commands",
        description="Re-run LOG's recorded sonar/compass/target inputs through uuvlab.onboard and "
        "compare the re-run plans, controls and thrusts with the recorded ones. "
        "Exit 0: IDENTICAL or WITHIN_TOLERANCE; 1: DIVERGED; 2: unusable log.",
    )
    p.add_argument("log", help=f"a log: {accepted_logs()}, or a rosbag2 folder")
    add_set_argument(p, "change one config key (what-if), e.g. pid.kp=0.6 or planner.rule=paper; repeatable")
    p.add_argument("--config", type=Path, help="controller config (JSON or TOML) replacing the recorded one")
    p.add_argument(
        "--tolerance",
        action="append",
        default=[],
        metavar="[SIGNAL=]ABS",
        help="absolute tolerance for all signals (1e-9) or one (control.yaw_moment_nm=1e-6); repeatable",
    )
    p.add_argument(
        "--order",
        choices=("auto", "links", "log"),
        default="auto",
        help="event order: follow recorded causal links (auto: when present) or log time",
    )
    p.add_argument("--topic-map", type=Path, help="TOML topic map for logs with other topic names")
    p.add_argument("--json", type=Path, metavar="OUT", help="write the full result as JSON")
    p.set_defaults(handler=run)


def print_result(result: ReplayResult, out: TextIO, order_asked: str = "auto") -> None:
    """The verdict and the per-signal table, for a terminal."""
    out.write(f"{result.log_path}\n")
    out.write(f"verdict: {result.verdict}\n")
    if result.order == "links":
        out.write(
            f"order: recorded causal links ({result.links_used} compass readings placed by their links; "
            f"log-time order would differ for {result.order_differences})\n"
        )
    else:
        why = "as asked" if order_asked == "log" else "the log records no causal links"
        out.write(f"order: log time ({why})\n")
    out.write(f"config: {result.config_source}; {result.events} input events\n")
    for table, (rec_only, new_only) in result.unmatched.items():
        if rec_only or new_only:
            out.write(f"unmatched {table}: {rec_only} recorded only, {new_only} re-run only\n")
    if result.verdict == "NOTHING_TO_COMPARE":
        out.write("the log records no plans, controls or thrust commands: outputs re-run, nothing compared\n")
        return
    out.write(
        f"\n{'signal':<30} {'matched':>8} {'identical':>9} {'max |diff|':>12} {'rms diff':>11}  first divergence\n"
    )
    for s in result.signals:
        d = s.first_divergence
        where = "-" if d is None else f"t={d.t_s:.3f} s: {d.recorded!r} -> {d.rerun!r}"
        out.write(
            f"{s.name:<30} {s.matched:>8} {s.identical:>9} {s.max_abs_diff:>12.4g} {s.rms_diff:>11.4g}  {where}\n"
        )
    d = result.first_divergence
    if d is not None:
        out.write(
            f"\nfirst divergence: {d.table}.{d.signal} at t={d.t_s:.6f} s (stamp {d.stamp_ns}); "
            f"recorded {d.recorded!r}, re-run {d.rerun!r}; input: {d.input}\n"
        )


def run(args: argparse.Namespace, out: TextIO | None = None) -> int:
    """Handler of ``uuvlab replay``."""
    from uuvlab.logs import open_log
    from uuvlab.replay import replay

    from .comparison import SIGNALS

    out = out or sys.stdout
    overrides = parse_overrides(args.overrides)
    tolerances = parse_tolerances(args.tolerance, SIGNALS)
    config = load_config_file(args.config) if args.config else None
    if args.json:
        OutputGuard.of((args.log, args.config, args.topic_map)).check("--json", args.json)
        check_json_out(args.json)
    log = open_log(args.log, topic_map=args.topic_map)
    result = replay(log, config=config, overrides=overrides or None, order=args.order, tolerances=tolerances)
    print_result(result, out, args.order)
    if args.json:
        try:
            write_json_atomic(args.json, result.to_dict(), indent=2, sort_keys=False)
        except OSError as err:
            raise UsageError(f"--json {args.json}: cannot write: {err.strerror or err}") from err
    return 1 if result.verdict == "DIVERGED" else 0
