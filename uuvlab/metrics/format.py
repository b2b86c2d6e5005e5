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
