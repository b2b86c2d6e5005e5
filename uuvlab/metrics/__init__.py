"""Run metrics (the paper's Table 6 and more) and campaign scoring (DESIGN 7).

``score_run(log) -> RunScore`` works on any object with the MissionLog
attributes (``uuvlab.logs.columns``). Nothing here imports Streamlit or a
plotting library; the campaign machinery (Dask, DuckDB) is imported only by
``uuvlab.metrics.campaign`` / ``store``.

Names are imported on first use, so that ``uuvlab.metrics.cli`` (the
command-line registrar) stays cheap to import.
"""

from __future__ import annotations

from uuvlab.lazy import lazy_exports

_EXPORTS = {
    "DeviationSeries": "deviation",
    "Gap": "deviation",
    "heading_deviation": "deviation",
    "MetricsError": "errors",
    "SettingsError": "errors",
    "StoreError": "errors",
    "FIGURES": "score",
    "FIGURE_NAMES": "score",
    "RunScore": "score",
    "ScoreSettings": "score",
    "Thresholds": "score",
    "score_run": "score",
    "Window": "windows",
    "ResultStore": "store",
    "compare_campaigns": "compare",
    "Comparison": "compare",
    "plan_campaign": "campaign",
    "run_campaign": "campaign",
    "RunTask": "campaign",
}

__all__ = sorted(_EXPORTS)


__getattr__ = lazy_exports(__name__, _EXPORTS, globals())


def __dir__() -> list:
    return sorted(list(globals()) + __all__)
