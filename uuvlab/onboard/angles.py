"""Angle wrapping: the one place in uuvlab where degrees are wrapped."""

from __future__ import annotations

import math


def wrap360(deg: float) -> float:
    """Wrap an angle in degrees to [0, 360).

    NaN stays NaN.
    """
    r = math.fmod(deg, 360.0)
    if r < 0.0:
        r += 360.0
    # A tiny negative input rounds up to exactly 360.0 above.
    if r >= 360.0:
        r = 0.0
    return r


def wrap180(deg: float) -> float:
    """Wrap an angle difference in degrees to (-180, 180].

    NaN stays NaN.
    """
    r = wrap360(deg)
    if r > 180.0:
        r -= 360.0
    return r
