"""The result of a scored run, decided in one place: PASS, FAIL or ERROR, and whether it
is what the campaign expected. The CLI, the reports and the dashboard all ask here."""

from __future__ import annotations

from enum import StrEnum
from typing import Any


class RunVerdict(StrEnum):
    """A scored (or checked) run's result. A StrEnum: it equals, formats and serialises (JSON,
    DuckDB, CSV, JUnit) as its plain name, so stored rows and reports are unchanged."""

    PASS = "PASS"
    FAIL = "FAIL"
    ERROR = "ERROR"


PASS, FAIL, ERROR = RunVerdict.PASS, RunVerdict.FAIL, RunVerdict.ERROR
RESULTS: tuple[RunVerdict, ...] = tuple(RunVerdict)


def _missing(value: Any) -> bool:
    """None, NaN or pandas' NA (whose comparisons cannot be made a bool)."""
    if value is None:
        return True
    try:
        return bool(value != value)
    except TypeError:
        return True


def verdict(status: Any, passed: Any) -> RunVerdict:
    """PASS / FAIL for a run scored ``ok`` (by its ``passed`` flag), ERROR for anything else."""
    if status != "ok":
        return ERROR
    return PASS if not _missing(passed) and bool(passed) else FAIL


def as_expected(status: Any, passed: Any, expected: Any) -> bool | None:
    """Whether a scored run came out as campaign.toml's ``expected`` (pass|fail) says; None
    when nothing is expected or the run has no result."""
    if expected not in ("pass", "fail") or status != "ok" or _missing(passed):
        return None
    return bool(passed) == (str(expected) == "pass")
