"""Table 6 of the commands: the desired headings scored as if they were compass readings."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from uuvlab.logs.model import MissionLog
from uuvlab.metrics import ScoreSettings
from uuvlab.metrics.openloop import command_score, commands_as_headings, open_loop_table6
from uuvlab.onboard import ControllerConfig
from uuvlab.replay import Rerun
from uuvlab.replay.events import EventStream

from .helpers import headings, make_log, table

#: four readings: shorter than the default minimum window on purpose (the arithmetic is the point)
SHORT = ScoreSettings(min_window_samples=1, min_window_duration_s=0.0)

T = [1.0, 2.0, 3.0, 4.0]


def _control(desired: list[float]) -> pd.DataFrame:
    return table("control", [{"t_s": t, "desired_heading_deg": d} for t, d in zip(T, desired)])


def _rerun(desired: list[float]) -> Rerun:
    """A re-run whose only outputs that matter here are its commands."""
    cfg = ControllerConfig()
    return Rerun(EventStream([], "log", 0, 0), cfg, "given", None, table("plan"), _control(desired), table("thrusters"))


def _log() -> MissionLog:
    # No target topic: the target (10 deg) is the recorded config's initial target, which the
    # view of the commands must keep. The vehicle's heading: 20, 15, 12, 11 -> e = 10, 5, 2, 1.
    cfg = ControllerConfig(initial_target_heading_deg=10.0)
    return make_log(heading=headings(T, [20.0, 15.0, 12.0, 11.0]), control=_control([10, 11, 9, 10]), config=cfg)


def test_command_score_scores_the_desired_headings() -> None:
    log = _log()
    s = command_score(log, log.control, SHORT)
    # e = 0, 1, -1, 0: arrival at t=1; max 1, mean 0, population std sqrt(2/4).
    assert s.target_source == "config" and s.window_start_s == 1.0 and s.window_samples == 4
    assert (s.max_abs_deviation_deg, s.mean_deviation_deg) == (1.0, 0.0)
    assert s.std_deviation_deg == pytest.approx(math.sqrt(0.5))
    # The log itself is untouched: its heading still scores e = 10, 5, 2, 1 (window from t=3: 2, 1).
    h = command_score(log, _control([20, 15, 12, 11]), SHORT)  # the commands equal to the heading: same figures
    assert (h.max_abs_deviation_deg, h.mean_deviation_deg, h.std_deviation_deg) == (2.0, 1.5, 0.5)
    assert log.heading["heading_deg"].tolist() == [20.0, 15.0, 12.0, 11.0]


def test_a_bare_control_table_still_scores() -> None:
    bare = pd.DataFrame({"t_s": T, "stamp_ns": [int(t * 1e9) for t in T], "desired_heading_deg": [12.0] * 4})
    view = commands_as_headings(bare)
    assert list(view.columns) == ["t_s", "stamp_ns", "log_time_ns", "seq", "heading_deg"]
    assert view["log_time_ns"].tolist() == bare["stamp_ns"].tolist() and view["seq"].tolist() == [0, 1, 2, 3]
    s = command_score(_log(), bare, SHORT)
    assert s.mean_deviation_deg == 2.0 and s.std_deviation_deg == 0.0


def test_open_loop_table6_rows() -> None:
    log = _log()
    rerun = _rerun([10, 10, 10, 10])
    t6 = open_loop_table6(log, rerun, SHORT)
    assert t6["what"].tolist() == [
        "heading, recorded (unchanged open-loop)",
        "commanded heading, recorded",
        "commanded heading, re-run",
    ]
    assert t6["mean_deviation_deg"].tolist() == [1.5, 0.0, 0.0]
    assert t6["max_abs_deviation_deg"].tolist() == [2.0, 1.0, 0.0]
    assert t6["window"].tolist() == [
        "3.00 .. 4.00 s (2 samples)",
        "1.00 .. 4.00 s (4 samples)",
        "1.00 .. 4.00 s (4 samples)",
    ]
    assert t6["passed"].tolist() == [True, True, True]
    # Re-run commands that never come within 2 deg: an empty window, and a failed run.
    far = open_loop_table6(log, _rerun([20, 20, 20, 20]), SHORT)
    assert far["window"].tolist()[-1] == "empty" and far["passed"].tolist()[-1] is False
    assert pd.isna(far["std_deviation_deg"].tolist()[-1])


def test_without_recorded_commands_there_is_no_recorded_commands_row() -> None:
    log = make_log(heading=headings(T, [10.0] * 4), config=ControllerConfig(initial_target_heading_deg=10.0))
    t6 = open_loop_table6(log, _rerun([10] * 4))
    assert t6["what"].tolist() == ["heading, recorded (unchanged open-loop)", "commanded heading, re-run"]
