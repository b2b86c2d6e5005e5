"""The ``uuvlab check`` verb (registered in ``uuvlab.cli``): recorded missions as regression tests.

Exit 0 when every log replays IDENTICAL / WITHIN_TOLERANCE (or a declared
NOTHING_TO_COMPARE), 1 when any diverged, 2 for unusable input (a bad path,
a malformed check.toml, a log that cannot be replayed).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from uuvlab.atomic import write_text_atomic
from uuvlab.cliargs import OutputGuard, Subparsers
from uuvlab.errors import UsageError

if TYPE_CHECKING:  # the registrar stays light
    from .check import CheckResult


def register(sub: Subparsers) -> None:
    """Add the ``check`` verb."""
    p = sub.add_parser(
        "check",
        help="regression gate: replay recorded logs through the installed onboard code, fail on any divergence",
        description="Replay every log (folders searched as `uuvlab score` does) through the installed "
        "onboard package and compare with the recorded commands. Expected differences are declared in a "
        'check.toml beside the logs ([logs."NAME"] with a required reason, and tolerance, ignore or '
        "nothing_to_compare). Exit 0: all IDENTICAL / WITHIN_TOLERANCE; 1: any DIVERGED (or an undeclared "
        "NOTHING_TO_COMPARE); 2: unusable input.",
    )
    p.add_argument("paths", nargs="+", metavar="DIR_OR_LOG", help="logs, folders of logs, or globs")
    from uuvlab.cliargs import add_set_argument

    add_set_argument(p, "change one config key for every replay (what-if), e.g. pid.kp=0.6; repeatable")
    p.add_argument(
        "--tolerance",
        action="append",
        default=[],
        metavar="[SIGNAL=]ABS",
        help="absolute tolerance for all signals (1e-9) or one (control.yaw_moment_nm=1e-6); repeatable; "
        "check.toml tolerances of a log take precedence",
    )
    p.add_argument(
        "--junit", type=Path, metavar="OUT.xml", help="write a JUnit XML report (an existing file is replaced)"
    )
    p.add_argument(
        "--summary", type=Path, metavar="OUT.md", help="write a Markdown summary (an existing file is replaced)"
    )
    p.add_argument(
        "--json",
        type=Path,
        metavar="OUT.json",
        help="write the results as JSON (per log: name, sha256, status, verdict, first divergence); "
        "an existing file is replaced; what --baseline reads",
    )
    p.add_argument(
        "--resim",
        action="store_true",
        help="also re-simulate each log in closed loop (installed code, --set applied) and check its Table 6 "
        "against the bounds of check.toml ([resim], or a log's resim = {...})",
    )
    p.add_argument(
        "--baseline",
        type=Path,
        metavar="FILE",
        help="the --json of an earlier check: a log that failed there fails only if it got worse "
        "(higher verdict, earlier first divergence); every other log as without it",
    )
    p.set_defaults(handler=run)


def _check_out(flag: str, path: Path | None) -> None:
    """An output that can be written: not a folder, in a folder that exists (checked before replaying)."""
    if path is None:
        return
    if path.is_dir():
        raise UsageError(f"{flag} {path}: is a folder (name a file)")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise UsageError(f"{flag} {path}: folder {folder} does not exist")


def input_guard(paths: Sequence[str], *extra: Path | str | None) -> OutputGuard:
    """The guard of a check or score: every log PATHS name, the settings files beside them, and ``extra``."""
    from .plan import TOML_NAME, find_runs

    found = find_runs(paths)
    settings = {
        folder / name for root, log in found for folder in (log.parent, root) for name in (TOML_NAME, "check.toml")
    }
    return OutputGuard.of([*(log for _, log in found), *sorted(settings), *extra])


def _write(flag: str, path: Path | None, text: str) -> None:
    if path is None:
        return
    try:
        write_text_atomic(path, text)
    except OSError as err:
        raise UsageError(f"{flag} {path}: cannot write: {err.strerror or err}") from err


def print_report(result: CheckResult, out: TextIO) -> None:
    """One line per log, a GitHub-Actions ``::error`` line per failure, every declared exception."""
    w = min(50, max([3] + [len(c.name) for c in result.logs]))
    for c in result.logs:
        print(f"{c.status:<5} {c.name:<{w}}  {c.message}", file=out)
    for c in result.logs:
        if c.status != "PASS":
            msg = c.message.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")
            path = c.path.replace("%", "%25").replace(",", "%2C").replace(":", "%3A")
            print(f"::error file={path},title=uuvlab check {c.status}::{c.name}: {msg}", file=out)
    if result.exceptions:
        print("declared exceptions:", file=out)
        unused = {id(e) for e in result.unused()}
        for e in result.exceptions:
            note = " (matched no checked log)" if id(e) in unused else ""
            print(f"  {e.log} ({e.file}): {e.describe()}; reason: {e.reason}{note}", file=out)
    from .check import not_checked_text

    n = len(result.logs)
    if result.baseline_path is not None:
        print(f"judged against the baseline {result.baseline_path}{not_checked_text(result)}", file=out)
    print(
        f"{n - result.failures - result.errors} of {n} passed, {result.failures} failed, {result.errors} errors",
        file=out,
    )


def run(args: argparse.Namespace, out: TextIO | None = None) -> int:
    """Handler of ``uuvlab check``."""
    from uuvlab.cliargs import parse_overrides, parse_tolerances
    from uuvlab.replay.comparison import SIGNALS

    from .check import check, junit_xml, markdown
    from .check_baseline import read_baseline

    out = out or sys.stdout
    overrides = parse_overrides(args.overrides)
    tolerances = parse_tolerances(args.tolerance, SIGNALS)
    guard = input_guard(args.paths, args.baseline)
    for flag, path in (("--junit", args.junit), ("--summary", args.summary), ("--json", args.json)):
        guard.check(flag, path)
        _check_out(flag, path)
    baseline = read_baseline(args.baseline) if args.baseline is not None else None
    result = check(args.paths, overrides, tolerances, baseline, resim=args.resim)
    print_report(result, out)
    _write("--junit", args.junit, junit_xml(result))
    _write("--summary", args.summary, markdown(result))
    if args.json is not None:
        _write("--json", args.json, json.dumps(result.to_dict(), indent=1, sort_keys=True, default=str) + "\n")
    if result.errors:
        first = next(c for c in result.logs if c.status == "ERROR")
        raise UsageError(f"{result.errors} log(s) could not be replayed; first: {first.name}: {first.message}")
    return result.exit_code
