"""fmt_value: the one formatter of figures for people."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from uuvlab.metrics.format import fmt_exact, fmt_setting, fmt_value


@pytest.mark.parametrize(
    ("value", "digits", "want"),
    [
        (1.23456, 3, "1.235"),
        (1.23456, 1, "1.2"),
        (-0.0004, 3, "-0.000"),
        (2, 3, "2.000"),
        (np.float64(0.5), 2, "0.50"),
        (np.int64(7), 0, "7"),
        (True, 1, "1.0"),
        (None, 3, "-"),
        (math.nan, 3, "-"),
        (np.nan, 1, "-"),
        (pd.NA, 3, "-"),
        ("abc", 3, "-"),
        (math.inf, 1, "inf"),
    ],
)
def test_fmt_value(value: object, digits: int, want: str) -> None:
    assert fmt_value(value, digits) == want


def test_default_is_three_decimals() -> None:
    assert fmt_value(3.14159) == "3.142"


@pytest.mark.parametrize(
    ("value", "want"),
    [
        (float(np.float32(0.3)), "0.3"),  # an ArduPilot PARM is a float32: 0.30000001192092896 as a double
        (0.5, "0.5"),
        (1234567.0, "1.23457e+06"),
        (6, "6"),
        ("V4.1.0", "V4.1.0"),
        (True, "True"),
        (None, "(not set)"),
    ],
)
def test_fmt_setting(value: object, want: str) -> None:
    assert fmt_setting(value) == want


@pytest.mark.parametrize(
    ("value", "want"),
    [
        (float(np.float32(0.0036)), "0.0036"),  # issue 23: diff printed 0.00359999994
        (float(np.float32(0.3)), "0.3"),
        (float(np.float32(99804.85)), "99804.85"),
        (0.53, "0.53"),  # a double that no float32 holds: its own shortest form
        (0.1 + 0.2, "0.30000000000000004"),
        (6.0, "6"),
        (float("nan"), "nan"),
        ("V4.1.0", "V4.1.0"),
        (None, "(missing)"),
    ],
)
def test_fmt_exact_is_the_shortest_round_trip(value: object, want: str) -> None:
    assert fmt_exact(value) == want
    if isinstance(value, float) and value == value:
        assert float(want) == value or float(np.float32(float(want))) == value  # it reads back
