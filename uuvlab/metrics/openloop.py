"""Table 6 of the commands, open-loop: what a re-run's desired headings would have scored.

A replay cannot move the vehicle: the recorded compass headings stay what
they were, so the heading Table 6 of a what-if re-run is the recorded one.
What changes is the command. This module scores the *commanded* heading
(the ``desired_heading_deg`` of every control output, one per compass
reading) against the target, with ``uuvlab.metrics.score_run`` itself: the
control outputs stand in for the compass readings of a view of the log,
everything else (target, window rule, thresholds) is the log's. Read it as
"Table 6 if the vehicle had tracked these commands perfectly".

(The metrics package has no function for re-run outputs yet; this goes
through its public API only, so the figures mean exactly what Table 6 means.)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from .score import RunScore, ScoreSettings, score_run

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog
    from uuvlab.replay import ReplayResult, Rerun

TABLE6 = ("max_abs_deviation_deg", "mean_deviation_deg", "std_deviation_deg")


def commands_as_headings(control: pd.DataFrame) -> pd.DataFrame:
    """A compass table (``columns.HEADING``) whose readings are ``control``'s desired headings."""
    stamps = control["stamp_ns"].to_numpy()
    return pd.DataFrame(
        {
            "t_s": control["t_s"].to_numpy(),
            "stamp_ns": stamps,
            # A bare control table (no recorder columns) still scores: stamp and row order stand in.
            "log_time_ns": control["log_time_ns"].to_numpy() if "log_time_ns" in control else stamps,
            "seq": control["seq"].to_numpy() if "seq" in control else np.arange(len(control), dtype=np.int64),
            "heading_deg": control["desired_heading_deg"].to_numpy(),
        }
    )


def command_score(
    log: MissionLog, control: pd.DataFrame, settings: ScoreSettings | None = None, plan: pd.DataFrame | None = None
) -> RunScore:
    """``score_run`` of the desired headings in ``control`` as if they were the compass readings.

    The view keeps the log's target, config and meta (the target rule is the
    log's); ``plan`` replaces the recorded plans (a re-run's) when given.
    """
    view = log.with_tables(
        heading=commands_as_headings(control), plan=log.plan if plan is None else plan, control=control
    )
    return score_run(view, settings=settings)


def open_loop_table6(
    log: MissionLog, result: ReplayResult | Rerun, settings: ScoreSettings | None = None
) -> pd.DataFrame:
    """Table 6 rows: the vehicle's heading (recorded), the recorded commands, the re-run commands.

    ``result`` is a ``ReplayResult`` (or ``Rerun``) of ``log``. Columns:
    ``what``, the three Table 6 figures, ``window``, ``passed``.
    """
    s = settings or ScoreSettings()
    cases: list[tuple[str, Callable[[], RunScore]]] = [
        ("heading, recorded (unchanged open-loop)", lambda: score_run(log, settings=s))
    ]
    if len(log.control):
        cases.append(("commanded heading, recorded", lambda: command_score(log, log.control, s)))
    cases.append(("commanded heading, re-run", lambda: command_score(log, result.control, s, result.plan)))
    rows: list[dict[str, Any]] = []
    for what, make in cases:
        sc = make()
        f = sc.figures
        rows.append({"what": what, **{k: f[k] for k in TABLE6}, "window": _window_text(f), "passed": sc.passed})
    return pd.DataFrame(rows)


def _window_text(f: dict[str, Any]) -> str:
    if f.get("window_start_s") is None:
        return "empty"
    return f"{f['window_start_s']:.2f} .. {f['window_end_s']:.2f} s ({f['window_samples']} samples)"
