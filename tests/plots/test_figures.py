"""Figure builders: what they draw for hand-made tables (wrap, saturation marks, residuals, budgets)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from uuvlab.logs import open_log
from uuvlab.metrics import openloop
from uuvlab.plots import mission
from uuvlab.plots import replay as rplots

REPO = Path(__file__).resolve().parents[2]
CASE1 = REPO / "datasets" / "paper" / "case-1.bag"


def _xy(tr):
    return np.asarray(tr.x, dtype=float), np.asarray(tr.y, dtype=float)


def test_heading_around_north_does_not_jump():
    dev = pd.DataFrame(
        {
            "t_s": [0.0, 1.0, 2.0],
            "target_deg": [0.0, 0.0, 0.0],
            "deviation_deg": [-1.0, 0.5, -0.5],
            "heading_deg": [359.0, 0.5, 359.5],
        }
    )
    fig = mission.heading_figure(dev)
    heading = next(t for t in fig.data if t.name == "compass heading")
    assert _xy(heading)[1].tolist() == [-1.0, 0.5, -0.5]


def test_saturated_commands_are_marked():
    n = 6
    thr = pd.DataFrame(
        {
            "t_s": np.arange(n, dtype=float),
            "t1_n": [1, 45, 2, 3, -45, 4.0],
            "t2_n": [0.0] * n,
            "t3_n": [0.0] * n,
            "t4_n": [0.0] * n,
            "saturated": [False, True, False, False, False, False],
            "yaw_saturated": [False, False, False, False, True, False],
        }
    )
    ctl = pd.DataFrame({"t_s": np.arange(n, dtype=float), "yaw_moment_nm": np.zeros(n)})
    fig = mission.thrust_figure(ctl, thr, max_thrust_n=45.0)
    marks = next(t for t in fig.data if t.name == "saturated")
    x, y = _xy(marks)
    assert x.tolist() == [1.0, 4.0] and y.tolist() == [45.0, 45.0]


def test_histogram_counts_only_the_window_in_view():
    dev = pd.DataFrame(
        {
            "t_s": np.arange(10.0),
            "deviation_deg": [9.0] * 3 + [0.0] * 7,
            "target_deg": 0.0,
            "in_window": [False] * 3 + [True] * 7,
        }
    )
    fig = mission.deviation_figure(dev, 0.0, 8.0)
    bars = next(t for t in fig.data if t.type == "bar")
    assert int(np.sum(bars.y)) == 6  # window samples t = 3..8


def test_long_series_stay_under_the_point_budget():
    n = 72_000  # one hour of compass readings at 20 Hz
    t = np.arange(n) / 20.0
    df = pd.DataFrame({"t_s": t, "alpha3_deg": np.sin(t / 10.0)})
    fig = mission.alpha3_figure(df, max_points=1500)
    x, _ = _xy(fig.data[0])
    assert 0 < x.size <= 1500
    assert len(fig.to_json()) < 40_000


def test_residual_wraps_compass_angles_only():
    assert rplots.residual("plan", "desired_heading_deg", np.array([359.0]), np.array([1.0])).tolist() == [2.0]
    assert rplots.residual("control", "yaw_moment_nm", np.array([359.0]), np.array([1.0])).tolist() == [-358.0]


def test_heading_overlays_do_not_jump_at_north():
    a = pd.DataFrame(
        {
            "t_s": [0.0, 1.0, 2.0],
            "_side": ["both"] * 3,
            "desired_heading_deg_recorded": [1.0, 359.0, 0.5],
            "desired_heading_deg_rerun": [2.0, 358.0, 359.5],
        }
    )
    fig = rplots.overlay_figure(a, "plan.desired_heading_deg")
    rec, new, res = (next(t for t in fig.data if t.name == n) for n in ("recorded", "re-run", "re-run - recorded"))
    assert _xy(rec)[1].tolist() == [1.0, -1.0, 0.5]
    assert _xy(new)[1].tolist() == [2.0, -2.0, -0.5]
    assert _xy(res)[1].tolist() == [1.0, -1.0, -1.0]


def test_config_table_marks_changes():
    rec = {"pid": {"kp": 0.53, "ki": 0.4}, "cruise_surge_n": 20.0}
    used = {"pid": {"kp": 0.6, "ki": 0.4}, "cruise_surge_n": 20.0}
    t = rplots.config_table(rec, used)
    assert t["key"].tolist() == ["pid.kp", "pid.ki", "cruise_surge_n"]
    assert t["changed"].tolist() == [True, False, False]
    assert rplots.config_table(None, used)["recorded"].tolist() == ["-"] * 3


def test_first_divergence_marked_on_both_rows():
    a = pd.DataFrame(
        {
            "t_s": [0.0, 1.0],
            "_side": ["both", "both"],
            "yaw_moment_nm_recorded": [1.0, 2.0],
            "yaw_moment_nm_rerun": [1.0, 3.0],
        }
    )
    fig = rplots.overlay_figure(a, "control.yaw_moment_nm", 1.0)
    lines = [s for s in fig.layout.shapes if s.x0 == 1.0 and s.x1 == 1.0]
    # one line over the figure's whole height: both rows, whose x axes are one (x matches x2)
    assert [(s.xref, s.yref, s.y0, s.y1) for s in lines] == [("x", "paper", 0, 1)]
    assert fig.layout.xaxis.matches == "x2"
    res = next(t for t in fig.data if t.name == "re-run - recorded")
    assert _xy(res)[1].tolist() == [0.0, 1.0]


def test_open_loop_scores_the_commanded_heading():
    log = open_log(CASE1)
    target = float(log.target["heading_deg"].iloc[0])
    on_target = log.control.assign(desired_heading_deg=target)
    s = openloop.command_score(log, on_target)
    assert (s.max_abs_deviation_deg, s.mean_deviation_deg, s.std_deviation_deg) == (0.0, 0.0, 0.0)
    off = log.control.assign(desired_heading_deg=(target - 1.0) % 360.0)
    s = openloop.command_score(log, off)
    assert s.window_samples == len(log.control) == 1201  # 1 deg is inside the band from the first command on
    assert s.max_abs_deviation_deg == 1.0 and s.std_deviation_deg == 0.0
    assert abs(s.mean_deviation_deg + 1.0) < 1e-9
    far = log.control.assign(desired_heading_deg=(target + 3.0) % 360.0)
    s = openloop.command_score(log, far)
    assert s.window_samples == 0 and not s.passed  # never within 2 deg: an empty window fails


def test_thrusts_without_a_yaw_moment_are_one_row_and_no_empty_trace():
    # thruster outputs only (as from ArduSub's RCOU): no yaw moment recorded, no saturation flags, T4 silent
    n = 5
    thr = pd.DataFrame({"t_s": np.arange(n, dtype=float), "t1_n": 1.0, "t2_n": -1.0, "t3_n": 2.0, "t4_n": np.nan})
    fig = mission.thrust_figure(pd.DataFrame(columns=["t_s", "yaw_moment_nm"]), thr)
    assert "yaxis2" not in fig.layout and fig.layout.yaxis.title.text == "thrust (N)"
    assert [t.name for t in fig.data] == ["T1", "T2", "T3"]
    assert all(len(t.x) == n for t in fig.data)
    assert fig.layout.title.text.startswith("Thrusts T1..T4")
