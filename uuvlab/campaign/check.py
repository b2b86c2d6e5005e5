"""The golden-log regression gate behind ``uuvlab check`` (docs/campaigns.md).

Every log named (folders searched as ``uuvlab score`` does) is replayed
through the installed onboard package; a log passes when the replay is
IDENTICAL or WITHIN_TOLERANCE once the exceptions declared for it in the
nearest ``check.toml`` (per-log tolerances, ignored signals, an accepted
NOTHING_TO_COMPARE, each with a required ``reason``) are applied. The result
is data (``CheckResult.to_dict()``); ``junit_xml`` and ``markdown`` render it.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from xml.etree import ElementTree as ET

from uuvlab.errors import UuvlabError
from uuvlab.metrics.errors import SettingsError

from .check_baseline import Baseline, judged
from .check_resim import RESIM_KEY, parse_bounds, toml_bounds, with_closed_loop
from .plan import find_runs
from .verdict import ERROR, FAIL, PASS, RunVerdict

CHECK_TOML = "check.toml"
_ENTRY_KEYS = {"reason", "tolerance", "ignore", "nothing_to_compare", "resim"}
_TABLE_ORDER = {"plan": 0, "control": 1, "thrusters": 2}


@dataclass(frozen=True)
class Declared:
    """One declared expected difference: which log, what is allowed, and why."""

    file: str
    log: str
    reason: str
    tolerances: dict[str, float] = field(default_factory=dict)
    ignore: tuple[str, ...] = ()
    nothing_to_compare: bool = False
    #: closed-loop bounds of this log (``--resim``), replacing the check.toml's [resim] table
    resim: dict[str, float] | None = None

    def describe(self) -> str:
        """What this exception allows, in one line (without the reason)."""
        parts = [f"tolerance {k}={v:g}" for k, v in self.tolerances.items()]
        parts += [f"ignore {s}" for s in self.ignore]
        if self.nothing_to_compare:
            parts.append("NOTHING_TO_COMPARE accepted")
        if self.resim is not None:
            parts.append("closed-loop bounds " + ", ".join(f"{k}={v:g}" for k, v in self.resim.items()))
        return ", ".join(parts) or "nothing"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "file": self.file,
            "log": self.log,
            "reason": self.reason,
            "tolerances": dict(self.tolerances),
            "ignore": list(self.ignore),
            "nothing_to_compare": self.nothing_to_compare,
            "resim": self.resim,
        }


@dataclass(frozen=True)
class LogCheck:
    """The gate's finding for one log."""

    name: str
    path: str
    status: RunVerdict
    verdict: str
    message: str
    first_divergence: dict[str, Any] | None = None
    exception: Declared | None = None
    sha256: str | None = None
    #: against ``--baseline``: change (same / better / worse / new), text, the baseline's finding
    baseline: dict[str, Any] | None = None
    #: with ``--resim``: world, credibility, closed-loop Table 6, bounds and the failed ones
    resim: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "name": self.name,
            "path": self.path,
            "sha256": self.sha256,
            "status": self.status,
            "verdict": self.verdict,
            "message": self.message,
            "first_divergence": self.first_divergence,
            "exception": None if self.exception is None else self.exception.to_dict(),
            "baseline": self.baseline,
            "resim": self.resim,
        }


@dataclass(frozen=True)
class CheckResult:
    """Every log's finding and every declared exception (used or not)."""

    logs: tuple[LogCheck, ...]
    exceptions: tuple[Declared, ...]
    overrides: dict[str, Any]
    #: the ``--baseline`` file, and its logs that were not checked this time
    baseline_path: str | None = None
    not_checked: tuple[str, ...] = ()

    @property
    def failures(self) -> int:
        """Logs that diverged (or had nothing to compare, undeclared)."""
        return sum(c.status == FAIL for c in self.logs)

    @property
    def errors(self) -> int:
        """Logs that could not be replayed."""
        return sum(c.status == ERROR for c in self.logs)

    @property
    def exit_code(self) -> int:
        """0 all pass, 1 any failure, 2 any log unusable."""
        return 2 if self.errors else 1 if self.failures else 0

    def unused(self) -> list[Declared]:
        """Declared exceptions that matched no checked log (stale declarations)."""
        used = {id(c.exception) for c in self.logs if c.exception is not None}
        return [e for e in self.exceptions if id(e) not in used]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: what ``--json`` writes and ``--baseline`` reads (check_baseline.FORMAT)."""
        from uuvlab.onboard.version import __version__

        from .check_baseline import FORMAT, VERSION

        return {
            "format": FORMAT,
            "version": VERSION,
            "uuvlab_version": __version__,
            "baseline": self.baseline_path,
            "not_checked": list(self.not_checked),
            "tests": len(self.logs),
            "failures": self.failures,
            "errors": self.errors,
            "exit_code": self.exit_code,
            "overrides": dict(self.overrides),
            "logs": [c.to_dict() for c in self.logs],
            "exceptions": [e.to_dict() for e in self.exceptions],
            "unused_exceptions": [e.to_dict() for e in self.unused()],
        }


def _signal_names() -> set[str]:
    from uuvlab.cliargs import tolerance_names
    from uuvlab.replay.comparison import SIGNALS

    return tolerance_names(SIGNALS)


def _entry(path: Path, log: str, raw: Any, known: set[str]) -> Declared:
    """One ``[logs."NAME"]`` table, checked (a reason is required)."""
    where = f'{path}: logs."{log}"'
    if not isinstance(raw, dict):
        raise SettingsError(where, "expected a table")
    reason = raw.get("reason")
    if not isinstance(reason, str) or not reason.strip():
        raise SettingsError(where, "missing required 'reason' (say why this difference is expected)")
    extra = sorted(set(raw) - _ENTRY_KEYS)
    if extra:
        raise SettingsError(where, f"unknown key(s) {', '.join(extra)} (known: {', '.join(sorted(_ENTRY_KEYS))})")
    tol = raw.get("tolerance", {})
    if isinstance(tol, int | float) and not isinstance(tol, bool):
        tol = {"*": tol}
    if not isinstance(tol, dict):
        raise SettingsError(where, "tolerance: expected a number or a table of SIGNAL = ABS")
    tolerances: dict[str, float] = {}
    for name, value in tol.items():
        if name != "*" and name not in known:
            raise SettingsError(where, f"tolerance: unknown signal {name!r}")
        if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0 or math.isnan(value):
            raise SettingsError(where, f"tolerance {name}: expected a number >= 0")
        tolerances[name] = float(value)
    ignore = raw.get("ignore", [])
    if not isinstance(ignore, list) or not all(isinstance(s, str) for s in ignore):
        raise SettingsError(where, "ignore: expected a list of signal names")
    for name in ignore:
        if name not in known:
            raise SettingsError(where, f"ignore: unknown signal {name!r}")
    ntc = raw.get("nothing_to_compare", False)
    if not isinstance(ntc, bool):
        raise SettingsError(where, "nothing_to_compare: expected true or false")
    bounds = parse_bounds(where, raw[RESIM_KEY]) if RESIM_KEY in raw else None
    return Declared(str(path), log, reason.strip(), tolerances, tuple(ignore), ntc, bounds)


def load_check_toml(path: Path) -> dict[str, Any]:
    """A check.toml's TOML document: a regular file inside its folder, capped in size and nesting."""
    from uuvlab.cliargs import read_text_input, require_inside

    require_inside(path, path.parent, "check file")
    try:
        return tomllib.loads(read_text_input(path, "check file"))
    except tomllib.TOMLDecodeError as err:
        raise SettingsError(str(path), f"not valid TOML: {err}") from err
    except RecursionError:  # tomllib recurses per nested array: a few thousand [ exhaust the stack
        raise SettingsError(str(path), "not valid TOML: nested too deeply") from None


def read_check_toml(path: Path) -> list[Declared]:
    """The exceptions a ``check.toml`` declares; any malformed entry is a SettingsError naming it."""
    data = load_check_toml(path)
    extra = sorted(set(data) - {"logs", RESIM_KEY})
    if extra:
        raise SettingsError(str(path), f'unknown key(s) {", ".join(extra)} (exceptions go under [logs."NAME"])')
    if RESIM_KEY in data:
        parse_bounds(f"{path}: [resim]", data[RESIM_KEY])
    logs = data.get("logs", {})
    if not isinstance(logs, dict):
        raise SettingsError(f"{path}: logs", 'expected tables [logs."NAME"]')
    known = _signal_names()
    return [_entry(path, name, raw, known) for name, raw in logs.items()]


def _toml_of(log: Path, root: Path, cache: dict[Path, list[Declared] | None]) -> tuple[Path, list[Declared]] | None:
    """The nearest check.toml from the log's folder up to ``root``, read once."""
    folder, top = log.parent.resolve(), root.resolve()
    while True:
        if folder not in cache:
            file = folder / CHECK_TOML
            cache[folder] = read_check_toml(file) if file.is_file() else None
        found = cache[folder]
        if found is not None:
            return folder, found
        if folder == top or top not in folder.parents:
            return None
        folder = folder.parent


def _exception_for(
    log: Path, root: Path, cache: dict[Path, list[Declared] | None]
) -> tuple[Declared | None, dict[str, float] | None]:
    """The log's declared exception, and its closed-loop bounds (its own, else the [resim] table's)."""
    hit = _toml_of(log, root, cache)
    if hit is None:
        return None, None
    folder, entries = hit
    rel = log.resolve().relative_to(folder).as_posix()
    exc = next((e for e in entries if e.log == rel), None)
    if exc is not None and exc.resim is not None:
        return exc, exc.resim
    return exc, toml_bounds(folder / CHECK_TOML)


def _divergence_text(d: Mapping[str, Any]) -> str:
    return (
        f"{d['table']}.{d['signal']} at t={d['t_s']:.3f} s from start: "
        f"recorded {d['recorded']!r}, re-run {d['rerun']!r}; input: {d['input']}"
    )


def _judge(result: Any, exc: Declared | None) -> tuple[RunVerdict, str, str, dict[str, Any] | None]:
    """(status, verdict, message, first divergence) of a replay once ``exc``'s ignores apply."""
    from uuvlab.replay.comparison import NOTHING_TO_COMPARE, verdict_of

    ignored = set(exc.ignore) if exc else set()
    kept = [s for s in result.signals if s.name not in ignored and s.signal not in ignored]
    recorded_any = result.verdict != NOTHING_TO_COMPARE
    verdict = verdict_of(kept, result.unmatched, recorded_any) if ignored else result.verdict
    if verdict == NOTHING_TO_COMPARE:
        if exc is not None and exc.nothing_to_compare:
            return PASS, verdict, "nothing to compare (declared)", None
        msg = "NOTHING_TO_COMPARE: the log records no plans, controls or thrusts (not declared in check.toml)"
        return FAIL, verdict, msg, None
    if verdict in ("IDENTICAL", "WITHIN_TOLERANCE"):
        return PASS, verdict, verdict, None
    firsts = [s.first_divergence for s in kept if s.first_divergence is not None]
    if not firsts:
        unmatched = "; ".join(
            f"{t}: {a} recorded only, {b} re-run only" for t, (a, b) in result.unmatched.items() if a or b
        )
        return FAIL, verdict, f"DIVERGED: unmatched outputs ({unmatched})", None
    first = vars(min(firsts, key=lambda d: (d.t_s, _TABLE_ORDER.get(d.table, 9)))).copy()
    return FAIL, verdict, f"DIVERGED: first divergence {_divergence_text(first)}", first


def _check_one(
    name: str,
    log: Path,
    exc: Declared | None,
    overrides: Mapping[str, Any],
    tolerances: Mapping[str, float],
    closed_loop: tuple[bool, dict[str, float] | None] = (False, None),
) -> LogCheck:
    from uuvlab.logs import open_log
    from uuvlab.replay import replay

    tol = dict(tolerances)
    if exc is not None:
        tol.update(exc.tolerances)
    try:
        opened = open_log(log)
        result = replay(opened, overrides=dict(overrides) or None, tolerances=tol)
    except UuvlabError as err:
        return LogCheck(name, str(log), ERROR, "ERROR", " ".join(str(err).split()), None, exc)
    status, verdict, message, first = _judge(result, exc)
    found = LogCheck(name, str(log), status, verdict, message, first, exc, opened.meta.sha256)
    return with_closed_loop(found, opened, overrides, closed_loop[1]) if closed_loop[0] else found


def check(
    paths: Sequence[str],
    overrides: Mapping[str, Any] | None = None,
    tolerances: Mapping[str, float] | None = None,
    baseline: Baseline | None = None,
    *,
    resim: bool = False,
) -> CheckResult:
    """Replay every log under ``paths`` and judge it against its declared exceptions
    (and, given a ``baseline``, against its earlier finding: ``check_baseline``; with
    ``resim``, its closed-loop Table 6 against the declared bounds: ``check_resim``).

    A bad PATH or a malformed ``check.toml`` raises (SettingsError); a log
    that cannot be replayed is an ERROR finding, the others still checked.
    """
    cache: dict[Path, list[Declared] | None] = {}
    runs = [(root, log, *_exception_for(log, root, cache)) for root, log in find_runs(paths)]
    logs = tuple(
        _check_one(log.relative_to(root).as_posix(), log, exc, overrides or {}, tolerances or {}, (resim, bounds))
        for root, log, exc, bounds in runs
    )
    declared = tuple(e for entries in cache.values() if entries for e in entries)
    if baseline is None:
        return CheckResult(logs, declared, dict(overrides or {}))
    logs = tuple(judged(c, baseline) for c in logs)
    missing = tuple(sorted(set(baseline.entries) - {c.name for c in logs}))
    return CheckResult(logs, declared, dict(overrides or {}), baseline.path, missing)


def junit_xml(result: CheckResult, suite: str = "uuvlab check") -> str:
    """One JUnit testsuite, one testcase per log (failure / error with the finding as its message)."""
    root = ET.Element("testsuites", name=suite, tests=str(len(result.logs)))
    root.set("failures", str(result.failures))
    root.set("errors", str(result.errors))
    ts = ET.SubElement(root, "testsuite", name=suite, tests=str(len(result.logs)))
    ts.set("failures", str(result.failures))
    ts.set("errors", str(result.errors))
    ts.set("skipped", "0")
    ts.set("time", "0")
    for c in result.logs:
        tc = ET.SubElement(ts, "testcase", name=c.name, classname="uuvlab.check")
        tc.set("time", "0")
        if c.status != PASS:
            kind = "failure" if c.status == FAIL else "error"
            el = ET.SubElement(tc, kind, message=c.message, type=c.verdict)
            el.text = c.message
        if c.exception is not None:
            out = ET.SubElement(tc, "system-out")
            out.text = (
                f"declared exception ({c.exception.file}): {c.exception.describe()}; reason: {c.exception.reason}"
            )
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def not_checked_text(result: CheckResult) -> str:
    """``; not checked this time: a, b`` for the baseline's logs this check did not see ('' for none)."""
    return "; not checked this time: " + ", ".join(result.not_checked) if result.not_checked else ""


def markdown(result: CheckResult) -> str:
    """A Markdown summary: the counts, one row per log, every declared exception."""
    n = len(result.logs)
    passed = n - result.failures - result.errors
    lines = ["# uuvlab check", ""]
    if result.overrides:
        lines += ["Overrides: " + ", ".join(f"`{k}={v!r}`" for k, v in result.overrides.items()), ""]
    lines += [f"**{passed} of {n} passed**, {result.failures} failed, {result.errors} errors.", ""]
    if result.baseline_path is not None:
        lines += [f"Judged against the baseline `{_cell(result.baseline_path)}`" + not_checked_text(result) + ".", ""]
    lines += ["| log | result | verdict | detail |", "|---|---|---|---|"]
    for c in result.logs:
        lines.append(f"| `{_cell(c.name)}` | {c.status} | {c.verdict} | {_cell(c.message)} |")
    lines += ["", "## Declared exceptions", ""]
    if not result.exceptions:
        lines.append("None.")
    used = {id(e) for e in result.exceptions} - {id(e) for e in result.unused()}
    for e in result.exceptions:
        note = "" if id(e) in used else " (matched no checked log)"
        lines.append(f"- `{_cell(e.log)}` ({_cell(e.file)}): {_cell(e.describe())}; reason: {_cell(e.reason)}{note}")
    return "\n".join(lines) + "\n"
