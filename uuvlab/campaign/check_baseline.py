"""``uuvlab check --json`` results as a baseline: what the gate found last time, to judge changes by.

The file ``--json OUT`` writes (``FORMAT``, version ``VERSION``) holds, per log, its
name (relative to the folder checked), sha256, status, verdict and first divergence.
Read back with ``--baseline FILE``, each log of the new check is compared with its
entry of the same name:

* **rank** of a finding: PASS (IDENTICAL) 0 < PASS (WITHIN_TOLERANCE, or a declared
  NOTHING_TO_COMPARE) 1 < FAIL 2 < ERROR 3;
* **worse**: a higher rank; or both diverged and the first divergence is now earlier,
  or at the same time in another signal or with another re-run value (the code does
  something else there than the code the baseline accepted); **better**: a lower rank,
  or a later first divergence; **same** otherwise; **new**: no entry of that name.

What a baseline pins is the first divergence: a change that leaves it as it was but
alters later commands is not seen (the first divergence is where the cause is).

With a baseline, a log that failed there too fails only when it is worse: a
divergence the baseline already had, at the same place or earlier, is accepted and
said so; any other log is judged on its own (a log that passed there and fails now
is worse, and fails).
A log that cannot be replayed is still an error (exit 2). Logs of the baseline that
were not checked this time are listed, not failed.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uuvlab.metrics.errors import SettingsError

from .verdict import RunVerdict

if TYPE_CHECKING:
    from .check import LogCheck

FORMAT = "uuvlab-check"
VERSION = 1
_RANK_PASS_EXACT, _RANK_PASS, _RANK_FAIL, _RANK_ERROR = 0, 1, 2, 3
#: Two first divergences closer than this (s) are at the same time.
SAME_TIME_S = 1e-9


@dataclass(frozen=True)
class BaselineEntry:
    """One log's finding in a baseline."""

    name: str
    sha256: str | None
    status: str
    verdict: str
    first_divergence: dict[str, Any] | None


@dataclass(frozen=True)
class Baseline:
    """The findings of an earlier ``uuvlab check --json``, by log name."""

    path: str
    entries: dict[str, BaselineEntry]


def _entry(path: Path, i: int, raw: Any) -> BaselineEntry:
    where = f"{path}: logs[{i}]"
    if not isinstance(raw, dict):
        raise SettingsError(where, "expected an object")
    for key in ("name", "status", "verdict"):
        if not isinstance(raw.get(key), str):
            raise SettingsError(where, f"missing or not text: {key!r}")
    first = raw.get("first_divergence")
    if first is not None and not (isinstance(first, dict) and isinstance(first.get("t_s"), int | float)):
        raise SettingsError(where, "first_divergence: expected null or an object with t_s")
    sha = raw.get("sha256")
    return BaselineEntry(raw["name"], sha if isinstance(sha, str) else None, raw["status"], raw["verdict"], first)


def read_baseline(path: Path) -> Baseline:
    """A baseline file, checked: the JSON of ``uuvlab check --json`` (SettingsError naming it otherwise)."""
    from uuvlab.cliargs import read_text_input

    try:
        doc = json.loads(read_text_input(path, "--baseline"))
    except (ValueError, RecursionError) as err:
        raise SettingsError(str(path), f"not valid JSON: {err}") from err
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise SettingsError(str(path), f"not a baseline: expected the JSON of `uuvlab check --json` (format {FORMAT})")
    if doc.get("version") != VERSION:
        raise SettingsError(str(path), f"baseline version {doc.get('version')!r}; this uuvlab reads {VERSION}")
    logs = doc.get("logs")
    if not isinstance(logs, list):
        raise SettingsError(str(path), "logs: expected a list")
    entries = [_entry(path, i, raw) for i, raw in enumerate(logs)]
    return Baseline(str(path), {e.name: e for e in entries})


def rank(status: str, verdict: str) -> int:
    """How bad a finding is (see the module docstring)."""
    if status == "ERROR":
        return _RANK_ERROR
    if status == "FAIL":
        return _RANK_FAIL
    return _RANK_PASS_EXACT if verdict == "IDENTICAL" else _RANK_PASS


def _where(first: Mapping[str, Any]) -> str:
    return f"{first.get('table')}.{first.get('signal')} at t={float(first['t_s']):.3f} s"


def change(before: BaselineEntry, status: str, verdict: str, first: Mapping[str, Any] | None) -> tuple[str, str]:
    """("same" | "better" | "worse", one line saying how) of a finding against its baseline entry."""
    was, now = rank(before.status, before.verdict), rank(status, verdict)
    text = f"baseline {before.status} {before.verdict}"
    if now != was:
        return ("worse" if now > was else "better"), f"{text}, now {status} {verdict}"
    b, n = before.first_divergence, first
    if b is None or n is None:
        return "same", text
    dt = float(n["t_s"]) - float(b["t_s"])
    moved = f"{text} (first divergence {_where(b)}, now {_where(n)})"
    if dt < -SAME_TIME_S:
        return "worse", moved
    if dt > SAME_TIME_S:
        return "better", moved
    same_signal = (n.get("table"), n.get("signal")) == (b.get("table"), b.get("signal"))
    if not same_signal:
        return "worse", moved
    if _value(n.get("rerun")) != _value(b.get("rerun")):
        return "worse", f"{text} (first divergence {_where(b)} re-ran to {b.get('rerun')!r}, now {n.get('rerun')!r})"
    return "same", f"{text} (first divergence {_where(b)}, re-run value {b.get('rerun')!r})"


def _value(v: Any) -> str:
    """A value as JSON text, so 0.1 read back from a file equals 0.1 re-run (floats round-trip exactly)."""
    return json.dumps(v, sort_keys=True, default=str)


def judged(check: LogCheck, baseline: Baseline) -> LogCheck:
    """A ``LogCheck`` judged against ``baseline``: its ``baseline`` field set, FAIL only when worse."""
    before = baseline.entries.get(check.name)
    if before is None:
        new = {"change": "new", "text": "not in the baseline"}
        return replace(check, baseline=new, message=f"{check.message} [new: not in the baseline]")
    how, text = change(before, check.status, check.verdict, check.first_divergence)
    info: dict[str, Any] = {"change": how, "text": text, "status": before.status, "verdict": before.verdict}
    info["first_divergence"] = before.first_divergence
    if before.sha256 and check.sha256 and before.sha256 != check.sha256:
        info["text"] = text + "; the log's bytes differ from the baseline's (another recording of that name)"
    status = check.status
    if status == "FAIL" and before.status == "FAIL" and how != "worse":
        status = RunVerdict.PASS  # the baseline had this divergence already (or a worse one): accepted, and said so
    return replace(check, status=status, baseline=info, message=f"{check.message} [{how}: {info['text']}]")
