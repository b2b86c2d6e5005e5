"""fmt_value: the one formatter of figures for people."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from uuvlab.metrics.format import fmt_value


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
