"""One formatter for figures shown to people (CLI tables, reports, the dashboard)."""

from __future__ import annotations

import math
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
