"""Angle wrapping over arrays: ``uuvlab.onboard``'s ``wrap360`` / ``wrap180`` element by element.

The same operations in the same order (``fmod``, which is exact, then the same
comparisons and the same single addition), so every element is the float the
scalar function gives (``tests/logs/test_angles.py`` checks it bit for bit).
NaN stays NaN; where the scalar functions refuse an infinity (``math.fmod``
raises), these give NaN.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def wrap360_array(values: Any) -> np.ndarray:
    """``wrap360`` of every element: degrees to [0, 360)."""
    with np.errstate(invalid="ignore"):
        r = np.fmod(np.asarray(values, dtype=float), 360.0)
    r = np.where(r < 0.0, r + 360.0, r)
    out: np.ndarray = np.where(r >= 360.0, 0.0, r)  # a tiny negative input rounds up to exactly 360.0
    return out


def wrap180_array(values: Any) -> np.ndarray:
    """``wrap180`` of every element: an angle difference in degrees to (-180, 180]."""
    r = wrap360_array(values)
    out: np.ndarray = np.where(r > 180.0, r - 360.0, r)
    return out
