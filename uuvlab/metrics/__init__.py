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

from typing import TYPE_CHECKING

from uuvlab.lazy import lazy_exports

if TYPE_CHECKING:  # every name of _EXPORTS, for type checkers; at run time each is imported on first use
    from .deviation import DeviationSeries as DeviationSeries
    from .deviation import Gap as Gap
    from .deviation import heading_deviation as heading_deviation
    from .errors import MetricsError as MetricsError
    from .errors import SettingsError as SettingsError
    from .format import fmt_value as fmt_value
    from .openloop import command_score as command_score
    from .openloop import open_loop_table6 as open_loop_table6
    from .score import FIGURE_NAMES as FIGURE_NAMES
    from .score import FIGURES as FIGURES
    from .score import RunScore as RunScore
    from .score import ScoreSettings as ScoreSettings
    from .score import Thresholds as Thresholds
    from .score import score_run as score_run
    from .windows import Window as Window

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
