"""The one PASS / FAIL / NOT EVALUATED / ERROR rule and the as-expected rule, over the values a row can hold."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from uuvlab.campaign.verdict import ERROR, FAIL, NOT_EVALUATED, PASS, RESULTS, as_expected, reason_text, verdict


@pytest.mark.parametrize(
    ("status", "passed", "want"),
    [
        ("ok", True, PASS),
        ("ok", np.bool_(True), PASS),
        ("ok", False, FAIL),
        ("ok", None, FAIL),  # scored, but no pass flag: not a pass
        ("ok", math.nan, FAIL),
        ("ok", pd.NA, FAIL),
        ("error", True, ERROR),  # an error row never passes, whatever its flag says
        ("error", None, ERROR),
        (None, True, ERROR),
        ("skipped", False, ERROR),
        ("not_evaluated", None, NOT_EVALUATED),  # scored, nothing to judge: never a pass
        ("not_evaluated", True, NOT_EVALUATED),
    ],
)
def test_verdict(status: object, passed: object, want: str) -> None:
    assert verdict(status, passed) == want


@pytest.mark.parametrize(
    ("status", "passed", "expected", "want"),
    [
        ("ok", True, "pass", True),
        ("ok", False, "fail", True),
        ("ok", True, "fail", False),
        ("ok", False, "pass", False),
        ("ok", True, None, None),  # nothing expected
        ("ok", True, math.nan, None),  # the store's NULL
        ("ok", True, "maybe", None),
        ("ok", pd.NA, "pass", None),  # no result
        ("error", False, "fail", None),  # an error is not the expected failure
    ],
)
def test_as_expected(status: object, passed: object, expected: object, want: bool | None) -> None:
    assert as_expected(status, passed, expected) is want


def test_results_are_the_four_words() -> None:
    assert RESULTS == ("PASS", "FAIL", "NOT EVALUATED", "ERROR")


def test_reasons_are_text_not_json() -> None:
    # the failures are stored as a JSON list; a reader gets sentences joined by "; "
    assert reason_text("ok", None, '["std deviation (deg) 3.987 > 3", "max |deviation| (deg) 9.000 > 5"]', None) == (
        "std deviation (deg) 3.987 > 3; max |deviation| (deg) 9.000 > 5"
    )
    assert reason_text("ok", None, "[]", None) == "" and reason_text("ok", None, None, None) == ""
    assert reason_text("error", "cannot read x.bag", None, None) == "cannot read x.bag"
    assert reason_text("not_evaluated", None, "[]", "flown in MANUAL") == "flown in MANUAL"
    assert as_expected("not_evaluated", None, "pass") is None  # nothing to compare with what was expected
