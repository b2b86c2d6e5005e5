"""One formatter for figures shown to people (CLI tables, reports, the dashboard)."""

from __future__ import annotations

import math
import struct
from typing import Any


def fmt_value(value: Any, digits: int = 3) -> str:
    """``value`` with ``digits`` decimals; ``-`` for a missing figure (None, NaN, pandas NA)."""
    if value is None:
        return "-"
    try:
        number = float(value)
    except (TypeError, ValueError):
        return "-"
    if math.isnan(number):
        return "-"
    return f"{number:.{digits}f}"


def fmt_setting(value: Any) -> str:
    """A setting as a person reads it: floats to 6 significant digits (an ArduPilot float32
    0.3, not 0.30000001192092896), other values as text, a missing one as ``(not set)``."""
    if value is None:
        return "(not set)"
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def _as_float32(number: float) -> float:
    """``number`` rounded to the nearest float32 (an overflow becomes inf)."""
    try:
        return float(struct.unpack("<f", struct.pack("<f", number))[0])
    except OverflowError:
        return math.copysign(math.inf, number)


def fmt_exact(value: Any) -> str:
    """A setting at its shortest round-trip text: the value, never rounded away, never padded.

    A float that a float32 holds exactly (an ArduPilot parameter, stored as float32
    and widened) is written at the float32's shortest form, ``0.0036``, not the
    widened float64's ``0.00359999994``; any other float at its own shortest form
    (``repr``); integral floats without ``.0``; other values as text.
    """
    if value is None:
        return "(missing)"
    if not isinstance(value, float) or not math.isfinite(value):
        return str(value)
    if value == int(value) and abs(value) < 1e15:
        return str(int(value))
    if _as_float32(value) == value:
        for digits in range(1, 10):  # 9 significant digits always round-trip a float32
            text = f"{value:.{digits}g}"
            if _as_float32(float(text)) == value:
                return text
    return repr(value)
