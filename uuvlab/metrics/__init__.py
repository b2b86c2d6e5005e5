"""Run metrics: the paper's Table 6 and more (DESIGN 7).

``score_run(log: MissionLog) -> RunScore`` (``uuvlab.logs.model``). The pure
figures only: ``deviation`` (e_h per compass reading), ``windows`` (which
samples count), ``figures`` (one function per figure group), ``settings``
(thresholds and the settings hash), ``score`` (``score_run``, ``RunScore``,
``FIGURES``), ``openloop`` (Table 6 of the commands) and ``format`` (the one
formatter for people). Nothing here imports Streamlit or a plotting library;
the campaign machinery (Dask, DuckDB) lives above, in ``uuvlab.campaign``.

Names are imported on first use, so that light importers stay light.
"""

from __future__ import annotations

from uuvlab.lazy import lazy_exports

_EXPORTS = {
    "DeviationSeries": "deviation",
    "Gap": "deviation",
    "heading_deviation": "deviation",
    "MetricsError": "errors",
    "SettingsError": "errors",
    "FIGURES": "score",
    "FIGURE_NAMES": "score",
    "RunScore": "score",
    "ScoreSettings": "score",
    "Thresholds": "score",
    "score_run": "score",
    "Window": "windows",
    "fmt_value": "format",
    "command_score": "openloop",
    "open_loop_table6": "openloop",
}

__all__ = sorted(_EXPORTS)


__getattr__ = lazy_exports(__name__, _EXPORTS, globals())


def __dir__() -> list[str]:
    return sorted(list(globals()) + __all__)
