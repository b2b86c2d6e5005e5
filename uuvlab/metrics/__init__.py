"""Run metrics (the paper's Table 6 and more) and campaign scoring (DESIGN 7).

``score_run(log) -> RunScore`` works on any object with the MissionLog
attributes (``uuvlab.logs.columns``). Nothing here imports Streamlit or a
plotting library; the campaign machinery (Dask, DuckDB) is imported only by
``uuvlab.metrics.campaign`` / ``store``.
"""

from .deviation import DeviationSeries, Gap, heading_deviation
from .errors import MetricsError, SettingsError, StoreError
from .score import FIGURE_NAMES, FIGURES, RunScore, ScoreSettings, Thresholds, score_run
from .windows import Window

__all__ = [
    "FIGURES", "FIGURE_NAMES", "DeviationSeries", "Gap", "MetricsError", "RunScore", "ScoreSettings",
    "SettingsError", "StoreError", "Thresholds", "Window", "heading_deviation", "score_run",
]
