"""Run metrics (the paper's Table 6 and more) and campaign scoring (DESIGN 7).

``score_run(log) -> RunScore`` works on any object with the MissionLog
attributes (``uuvlab.logs.columns``). Nothing here imports Streamlit or a
plotting library; the campaign machinery (Dask, DuckDB) is imported only by
``uuvlab.metrics.campaign`` / ``store``.

Names are imported on first use, so that ``uuvlab.metrics.cli`` (the
command-line registrar) stays cheap to import.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "DeviationSeries": "deviation", "Gap": "deviation", "heading_deviation": "deviation",
    "MetricsError": "errors", "SettingsError": "errors", "StoreError": "errors",
    "FIGURES": "score", "FIGURE_NAMES": "score", "RunScore": "score", "ScoreSettings": "score",
    "Thresholds": "score", "score_run": "score",
    "Window": "windows",
    "ResultStore": "store",
    "compare_campaigns": "compare", "Comparison": "compare",
    "plan_campaign": "campaign", "run_campaign": "campaign", "RunTask": "campaign",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'uuvlab.metrics' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list:
    return sorted(list(globals()) + __all__)
