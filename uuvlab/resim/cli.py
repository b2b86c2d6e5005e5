"""``uuvlab resim LOG``: the recorded, baseline and what-if Table 6 rows and the credibility.

Exit 0 when the re-simulation ran (whatever its credibility, which it prints first),
2 for a log that cannot be re-simulated (one line naming what is missing) or a bad
request. The verb (its parser and the one-log run) is this module's; ``uuvlab.campaign.sweep``
adds ``--sweep`` (several logs and settings, scored into the campaign store) on top of it,
because writing the store is campaign machinery, a layer above this one: ``uuvlab.cli``
registers the verb here and hands its parser to ``campaign.sweep.add_sweep``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from uuvlab.cliargs import Subparsers
from uuvlab.errors import UsageError

if TYPE_CHECKING:  # the registrar stays light
    from .result import ResimResult

#: --out suffix -> the writer format used when --format is not given.
_SUFFIX_FORMAT = {".bag": "ros1", ".mcap": "mcap", ".db3": "ros2-sqlite3"}
OUT_FORMATS = ("ros1", "ros2-mcap", "ros2-sqlite3", "mcap", "mcap-ros1")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of one re-simulation (``uuvlab resim LOG ...``)."""
    p.add_argument("logs", nargs="+", metavar="LOG", help="ROS 1 bag, ROS 2 bag folder, .db3, .mcap or .zip")
    from uuvlab.cliargs import add_set_argument

    add_set_argument(
        p, "change one config key for the what-if, e.g. pid.kp=0.8 or planner.planning_distance_m=5; repeatable"
    )
    p.add_argument("--config", type=Path, help="controller config (JSON or TOML) replacing the recorded one")
    p.add_argument(
        "--world",
        choices=("auto", "scenario", "log"),
        default="auto",
        help="the recorded scenario, a world reconstructed from the log's data, or auto (scenario when recorded)",
    )
    p.add_argument("--ensemble", type=int, default=0, metavar="N", help="N more what-if runs: the band of Table 6")
    p.add_argument("--seed", type=int, help="noise seed of both runs (default: the recorded scenario's)")
    p.add_argument("--topic-map", type=Path, help="TOML topic map for logs with other topic names")
    p.add_argument(
        "--target-deg",
        metavar="DEG|T:DEG,...",
        help="target heading for a log without one: fixed (45) or a schedule (0:45,60:90; t in s from the start)",
    )
    p.add_argument(
        "--use-ground-truth",
        action="store_true",
        help="world=log: read the simulator's ground truth (/sim/*) for the surge speed (never read otherwise)",
    )
    p.add_argument(
        "--surge-mps",
        metavar="V|LO:HI",
        help="world=log: the surge speed the log cannot tell (default: from the walls, else the cruise thrust)",
    )
    p.add_argument(
        "--thrust-n-per-unit",
        type=float,
        metavar="K",
        help="a linear thrust curve (newtons per unit command) for a log whose thruster commands are normalised",
    )
    p.add_argument("--json", type=Path, metavar="OUT", help="write the result as JSON")
    p.add_argument("--out", type=Path, metavar="LOG", help="write the what-if run as a log (must not exist)")
    p.add_argument("--format", choices=OUT_FORMATS, help="format of --out (default by suffix: .bag ros1, .mcap mcap)")


def register(sub: Subparsers) -> argparse.ArgumentParser:
    """Add the ``resim`` verb (one log, one setting; handler ``run``) and return its parser."""
    p = sub.add_parser(
        "resim",
        help="re-simulate a log in closed loop with other settings (what-if), with a credibility verdict",
        description="Re-simulate LOG in the world it was recorded in (its scenario, or one reconstructed "
        "from its data): the recorded config (baseline, which says how far to trust the answer) and the "
        "what-if, both through the real onboard controller. Prints the recorded, baseline and what-if "
        "Table 6 rows. With --sweep, every LOG (files or campaign folders) once per setting, each setting "
        "scored into the campaign database as a campaign of its own. Exit 0: done; 2: unusable log or bad request.",
    )
    add_arguments(p)
    p.set_defaults(handler=run)
    return p


def out_format(path: Path, given: str | None) -> str:
    """The writer format of ``--out``: as given, else by the file's suffix (a folder: rosbag2 with mcap)."""
    return given or _SUFFIX_FORMAT.get(path.suffix.lower(), "ros2-mcap")


def _row(label: str, t6: Mapping[str, object]) -> str:
    from uuvlab.metrics.format import fmt_value

    passed = "PASS" if t6["passed"] else "FAIL"
    return (
        f"{label:<10} {fmt_value(t6['max_abs_deviation_deg']):>11} {fmt_value(t6['mean_deviation_deg']):>11} "
        f"{fmt_value(t6['std_deviation_deg']):>10}  {passed}\n"
    )


def _signed(value: float | None) -> str:
    """A difference with its sign; '-' when only one of the runs has the figure."""
    return "-" if value is None else f"{value:+.3f}"


def credibility_line(result: ResimResult) -> str:
    """The verdict and what it rests on, in one line."""
    c = result.credibility
    if c.verdict == "EXACT":
        why = f"baseline IDENTICAL to the recording, {c.signals_identical} of {c.signals_compared} signals bit for bit"
    else:
        d = c.table6_diff
        b = c.bounds
        why = (
            f"baseline - recorded: max|e| {_signed(d['max_abs_deviation_deg'])} (bound {b['max_abs_deviation_deg']:g}), "
            f"mean {_signed(d['mean_deviation_deg'])} ({b['mean_deviation_deg']:g}), "
            f"std {_signed(d['std_deviation_deg'])} ({b['std_deviation_deg']:g}) deg; "
            f"heading RMS {c.heading_rms_deg:.3f} deg ({b['heading_rms_deg']:g}); commands {c.replay_verdict}"
        )
    line = f"credibility: {c.verdict} ({why})\n"
    for reason in c.reasons:
        line += f"  not CLOSE: {reason}\n"
    return line


def model_line(model: object) -> str:
    """The identified model in one line: the one summary the CLI, JSON and report share (``YawModel.summary``)."""
    summary = getattr(model, "summary", None)
    return f"model: {summary()}\n" if callable(summary) else ""


def effect_lines(result: ResimResult) -> str:
    """The what-if's effect (what-if - baseline) per figure, with its band and whether it is told from zero."""
    band, dist = result.effect_band, result.distinguishable
    parts = []
    for key, label in (
        ("max_abs_deviation_deg", "max|e|"),
        ("mean_deviation_deg", "mean e"),
        ("std_deviation_deg", "std e"),
    ):
        lo, hi = band[key]
        told = "distinguishable from zero" if dist[key] else "not distinguishable from zero"
        parts.append(f"  {label:<7} {result.effect[key]:+.3f} deg [{lo:+.3f}, {hi:+.3f}] {told}")
    return "effect (what-if - baseline, band):\n" + "\n".join(parts) + "\n"


def print_result(result: ResimResult, out: TextIO) -> None:
    """Credibility first, then the three Table 6 rows (and the model and band when there are)."""
    out.write(f"{result.log_path}\n")
    out.write(f"world: {result.world.describe()}\n")
    out.write(credibility_line(result))
    setting = ", ".join(f"{k}={v!r}" for k, v in result.overrides.items()) or "none (the recorded config)"
    out.write(f"what-if: {setting}; seed {result.seed}\n")
    if result.world.controller == "foreign":
        from .world import FOREIGN_MODE

        out.write(f"mode: {FOREIGN_MODE} (not a re-run of the recorded controller)\n")
    if result.world.validation is not None:
        out.write(f"model validation: {result.world.validation.describe()}\n")
    if result.world.surge is not None:
        out.write(f"surge prior: {result.world.surge.describe()}\n")
    out.write(model_line(result.model))
    out.write(f"\n{'run':<10} {'max|e| deg':>11} {'mean e deg':>11} {'std e deg':>10}  verdict\n")
    for label, t6 in result.table6().items():
        out.write(_row("what-if" if label == "whatif" else label, t6))
    exact = result.credibility.verdict == "EXACT"
    if not exact and result.world.controller != "foreign":  # another controller's run: nothing to carry onto
        est = {**result.estimate, "passed": result.estimate_passed}
        out.write(_row("estimate", est))
        out.write("(estimate = recorded + what-if - baseline: the setting's change carried onto the recording)\n")
    out.write(effect_lines(result))
    band = result.band if exact else result.estimate_band
    if band:
        what = "what-if" if exact else "estimate"
        out.write(
            f"\nensemble of {len(result.ensemble)} (+ the what-if{' and the surge prior ends' if result.ends else ''}), {what} band: "
            + ", ".join(f"{k} [{lo:.3f}, {hi:.3f}]" for k, (lo, hi) in band.items())
            + "\n"
        )


def check_out(path: Path) -> None:
    """``--out`` must not exist (checked before simulating, so no run is wasted)."""
    if path.exists() or path.is_symlink():
        raise UsageError(f"--out {path}: exists already; uuvlab never overwrites (choose another --out)")


def run(args: argparse.Namespace, out: TextIO | None = None) -> int:
    """Handler of ``uuvlab resim LOG`` (one log, one setting)."""
    from uuvlab.atomic import write_json_atomic
    from uuvlab.cliargs import OutputGuard, check_json_out, load_config_file, parse_overrides
    from uuvlab.logs import open_log

    from .api import resim

    out = out or sys.stdout
    if len(args.logs) != 1:
        raise UsageError("give one LOG, or several with --sweep KEY=LO:HI:N")
    overrides = parse_overrides(args.overrides)
    config = load_config_file(args.config) if args.config else None
    guard = OutputGuard.of((*args.logs, args.config, args.topic_map))
    guard.check("--json", args.json)
    guard.check("--out", args.out)
    if args.json:
        check_json_out(args.json)
    if args.out:
        check_out(args.out)
    from uuvlab.logs.model import target_option

    target = target_option(args.target_deg)
    log = open_log(args.logs[0], topic_map=args.topic_map)
    if target is not None and log.target.empty:
        log = log.with_target(target)  # a heading-only log: scored, and its world steered, by the target given
    from .priors import parse_surge

    try:
        surge = parse_surge(args.surge_mps)
    except ValueError as err:
        raise UsageError(str(err)) from err
    result = resim(
        log,
        overrides or None,
        config,
        world=args.world,
        ensemble=args.ensemble,
        seed=args.seed,
        use_ground_truth=args.use_ground_truth,
        surge_mps=surge,
        thrust_n_per_unit=args.thrust_n_per_unit,
    )
    print_result(result, out)
    if args.out:
        from uuvlab.logs.writers import write_log

        records = result.whatif.records or ()
        write_log(records, args.out, out_format(args.out, args.format))
        out.write(f"--out: the what-if run is written to {args.out}\n")
    if args.json:
        try:
            write_json_atomic(args.json, result.to_dict(), indent=2, sort_keys=False)
        except OSError as err:
            raise UsageError(f"--json {args.json}: cannot write: {err.strerror or err}") from err
    return 0
