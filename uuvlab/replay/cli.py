"""``uuvlab replay``: re-run a log through the onboard package, CI-friendly exit codes.

Exit 0 for IDENTICAL or WITHIN_TOLERANCE (and NOTHING_TO_COMPARE, which it
says loudly), 1 for DIVERGED, 2 for a log that cannot be replayed.
"""

from __future__ import annotations

import argparse
import json
import sys
import tomllib
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from uuvlab.atomic import write_json_atomic
from uuvlab.errors import UsageError

if TYPE_CHECKING:  # the CLI registrar stays light: the onboard config and the result only for typing
    from uuvlab.onboard import ControllerConfig

    from .result import ReplayResult


def add_set_argument(p: argparse.ArgumentParser, help_text: str) -> None:
    """``--set KEY=VALUE`` (repeatable, into ``args.overrides``), as every what-if verb takes it."""
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help=help_text)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``replay`` verb."""
    p = sub.add_parser(
        "replay",
        help="re-run a log through the onboard controller and compare with the recorded commands",
        description="Re-run LOG's recorded sonar/compass/target inputs through uuvlab.onboard and "
        "compare the re-run plans, controls and thrusts with the recorded ones. "
        "Exit 0: IDENTICAL or WITHIN_TOLERANCE; 1: DIVERGED; 2: unusable log.",
    )
    p.add_argument("log", help="ROS 1 bag, ROS 2 bag folder, .db3, .mcap or .zip")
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


#: a --config file larger than this is no controller config (read whole otherwise)
CONFIG_MAX_BYTES = 1 << 20


def _value(text: str) -> Any:
    """A --set value: JSON when it parses (numbers, true, lists), else the bare text."""
    try:
        return json.loads(text)
    except ValueError:
        return text  # a bare word such as paper or exact
    except RecursionError:
        raise UsageError(f"--set value {text[:20]!r}...: nested too deeply") from None


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """``["pid.kp=0.6", "planner.rule=paper"]`` -> ``{"pid.kp": 0.6, "planner.rule": "paper"}``."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise UsageError(f"--set {item!r}: expected KEY=VALUE, e.g. pid.kp=0.6")
        out[key.strip()] = _value(value.strip())
    return out


def tolerance_names() -> set[str]:
    """The names ``--tolerance`` takes: every compared signal, bare and as ``table.signal``."""
    from .comparison import SIGNALS

    return {n for table, names in SIGNALS.items() for s in names for n in (s, f"{table}.{s}")}


def parse_tolerances(items: list[str]) -> dict[str, float]:
    """``["1e-9", "yaw_moment_nm=1e-6"]`` -> ``{"*": 1e-9, "yaw_moment_nm": 1e-6}``; unknown signals refused."""
    out: dict[str, float] = {}
    known: set[str] | None = None
    for item in items:
        key, sep, value = item.rpartition("=")
        name = key.strip() if sep else "*"
        if name != "*":
            known = tolerance_names() if known is None else known
            if name not in known:
                from .comparison import SIGNALS

                listed = ", ".join(f"{t}.{s}" for t, names in SIGNALS.items() for s in names)
                raise UsageError(f"--tolerance {item!r}: unknown signal {name!r} (known: {listed})")
        try:
            tol = float(value)
        except ValueError:
            raise UsageError(f"--tolerance {item!r}: {value!r} is not a number") from None
        if not tol >= 0:
            raise UsageError(f"--tolerance {item!r}: must be >= 0")
        out[name] = tol
    return out


def load_config_file(path: Path) -> ControllerConfig:
    """A ControllerConfig from a JSON or TOML file (bare, or under a "controller" key)."""
    from uuvlab.errors import ConfigError
    from uuvlab.onboard import ControllerConfig

    kind = "TOML" if path.suffix.lower() == ".toml" else "JSON"
    try:
        with path.open("rb") as fh:
            raw = fh.read(CONFIG_MAX_BYTES + 1)
    except OSError as err:
        raise UsageError(f"--config {path}: cannot read: {err.strerror or err}") from err
    if len(raw) > CONFIG_MAX_BYTES:
        raise UsageError(f"--config {path}: larger than {CONFIG_MAX_BYTES} bytes: no controller config")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise UsageError(f"--config {path}: not UTF-8 text (a binary file?), expected {kind}") from None
    try:
        data = tomllib.loads(text) if kind == "TOML" else json.loads(text)
    except ValueError as err:  # tomllib.TOMLDecodeError and json's errors are ValueErrors
        raise UsageError(f"--config {path}: not valid {kind}: {err}") from err
    except RecursionError:
        raise UsageError(f"--config {path}: nested too deeply to be a controller config") from None
    if isinstance(data, dict) and "controller" in data:
        data = data["controller"]
    try:
        return ControllerConfig.from_dict(data)
    except ConfigError as err:
        raise UsageError(f"--config {path}: {err}") from err


def check_json_out(path: Path) -> None:
    """A ``--json`` target that can be written: not a folder, in a folder that exists (checked before replaying)."""
    if path.is_dir():
        raise UsageError(f"--json {path}: is a folder (name a file)")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise UsageError(f"--json {path}: folder {folder} does not exist")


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

    out = out or sys.stdout
    overrides = parse_overrides(args.overrides)
    tolerances = parse_tolerances(args.tolerance)
    config = load_config_file(args.config) if args.config else None
    if args.json:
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
