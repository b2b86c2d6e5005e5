"""The array wrappers against onboard's scalar wrap360 / wrap180, element for element, bit for bit."""

from __future__ import annotations

import math
import struct

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from uuvlab.logs.angles import wrap180_array, wrap360_array
from uuvlab.onboard import wrap180, wrap360

EDGES = [0.0, -0.0, 360.0, -360.0, 180.0, -180.0, 540.0, -1e-17, -1e-300, 5e-324, -5e-324, 359.99999999999994,
         -359.99999999999994, 1e300, -1e300, 720.0000000000001, math.nan]  # fmt: skip


def bits(x: float) -> bytes:
    return struct.pack("<d", x)


def same(arr: np.ndarray, scalar, values) -> None:  # type: ignore[no-untyped-def]
    for got, v in zip(arr.tolist(), values):
        want = scalar(v)
        assert (math.isnan(got) and math.isnan(want)) or bits(got) == bits(want), (v, got, want)


def test_edges() -> None:
    same(wrap360_array(EDGES), wrap360, EDGES)
    same(wrap180_array(EDGES), wrap180, EDGES)


@given(st.lists(st.floats(allow_infinity=False), min_size=1, max_size=50))
def test_any_finite_floats(values: list[float]) -> None:
    same(wrap360_array(values), wrap360, values)
    same(wrap180_array(values), wrap180, values)


def test_infinity_is_nan_where_the_scalar_refuses_it() -> None:
    assert np.isnan(wrap360_array([math.inf, -math.inf])).all()
