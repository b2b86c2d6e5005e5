"""The result of a scored run, decided in one place: PASS, FAIL, NOT EVALUATED or ERROR, and
whether it is what the campaign expected. The CLI, the reports and the dashboard all ask here.

NOT EVALUATED is a run that was read and scored but has nothing Table 6 can judge: no reading
with a heading controller engaged (an ArduSub log flown in MANUAL), or a window shorter than the
minimum (``uuvlab.metrics.windows``). The store keeps it as status ``not_evaluated`` with the
reason in ``not_evaluated_reason``; it is never a pass, and not an error either (``score`` exits
0 for it, JUnit marks it skipped with the reason)."""

from __future__ import annotations

from enum import StrEnum
from typing import Any


class RunVerdict(StrEnum):
    """A scored (or checked) run's result. A StrEnum: it equals, formats and serialises (JSON,
    DuckDB, CSV, JUnit) as its plain name, so stored rows and reports are unchanged."""

    PASS = "PASS"
    FAIL = "FAIL"
    NOT_EVALUATED = "NOT EVALUATED"
    ERROR = "ERROR"


PASS, FAIL, ERROR = RunVerdict.PASS, RunVerdict.FAIL, RunVerdict.ERROR
NOT_EVALUATED = RunVerdict.NOT_EVALUATED
#: The store's ``status`` of a run scored but not evaluated (beside ``ok`` and ``error``).
NOT_EVALUATED_STATUS = "not_evaluated"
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
    """PASS / FAIL for a run scored ``ok`` (by its ``passed`` flag), NOT EVALUATED for one stored
    ``not_evaluated``, ERROR for anything else."""
    if status == NOT_EVALUATED_STATUS:
        return NOT_EVALUATED
    if status != "ok":
        return ERROR
    return PASS if not _missing(passed) and bool(passed) else FAIL


def score_verdict(score: Any) -> RunVerdict:
    """The verdict of a ``RunScore`` in hand (a run scored in this process): NOT EVALUATED, PASS or FAIL."""
    return NOT_EVALUATED if not score.evaluated else (PASS if score.passed else FAIL)


def status_of(score: Any) -> str:
    """The store's ``status`` of a scored ``RunScore``: ``ok``, or ``not_evaluated``."""
    return "ok" if score.evaluated else NOT_EVALUATED_STATUS


def reason_text(status: Any, error: Any, failures: Any, not_evaluated_reason: Any) -> str:
    """Why a stored run came out as it did, as plain text ("" for a pass): the error, the reason it was
    not evaluated, or the failed checks (stored as a JSON list) joined by "; "."""
    import json

    if status == NOT_EVALUATED_STATUS:
        return "" if _missing(not_evaluated_reason) else str(not_evaluated_reason)
    if status != "ok":
        return "" if _missing(error) else str(error)
    if isinstance(failures, (list, tuple)):
        return "; ".join(str(f) for f in failures)
    if not isinstance(failures, str) or not failures:
        return ""
    try:
        items = json.loads(failures)
    except ValueError:
        return failures
    return "; ".join(str(f) for f in items) if isinstance(items, list) else str(items)


def as_expected(status: Any, passed: Any, expected: Any) -> bool | None:
    """Whether a scored run came out as campaign.toml's ``expected`` (pass|fail) says; None
    when nothing is expected or the run has no result."""
    if expected not in ("pass", "fail") or status != "ok" or _missing(passed):
        return None
    return bool(passed) == (str(expected) == "pass")
