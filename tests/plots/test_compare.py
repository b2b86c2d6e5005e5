"""The Compare figure: runs overlaid on the aligned axis, legend groups, thrust choice, budgets."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from uuvlab.metrics.align import Alignment, RunAxis
from uuvlab.metrics.events import Event, EventSet
from uuvlab.plots import compare as pc
from uuvlab.plots.mission import figure_bytes


def _run(name: str, origin: float | None, n: int = 11, *, gt: bool = True, reason: str = "") -> pc.CompareRun:
    t = np.linspace(0.0, (n - 1) * 0.1, n)
    dev = pd.DataFrame({"t_s": t, "deviation_deg": np.sin(t)})
    plan = pd.DataFrame({"t_s": t, "alpha3_deg": 2 * t, "lateral_offset_m": -t, "status": ["OK"] * n})
    truth = pd.DataFrame({"t_s": t, "lateral_offset_m": t / 10}) if gt else pd.DataFrame()
    thr = pd.DataFrame({"t_s": t, "t1_n": t, "t2_n": -3 * t, "t3_n": 0 * t, "t4_n": 2 * t})
    axis = RunAxis(f"/{name}.bag", "arrival", origin, reason)
    return pc.CompareRun(name, axis, dev, plan, truth, thr)


def _traces(fig, name):
    return [tr for tr in fig.data if tr.name == name]


def test_each_run_is_drawn_on_its_aligned_axis_in_four_panels() -> None:
    runs = [_run("a", 0.3), _run("b", 0.5, gt=False)]
    fig = pc.compare_figure(runs, Alignment("arrival"))
    a, b = _traces(fig, "a"), _traces(fig, "b")
    assert [tr.yaxis for tr in a] == ["y", "y2", "y3", "y4"]
    # x = t - the run's arrival: a's first sample (t = 0) at -0.3, b's at -0.5
    assert float(np.asarray(a[0].x)[0]) == pytest.approx(-0.3) and float(np.asarray(b[0].x)[0]) == pytest.approx(-0.5)
    assert np.asarray(a[1].y, dtype=float)[-1] == pytest.approx(2.0)  # alpha3 = 2 t at t = 1
    # lateral: a has ground truth (t / 10), b only the sonar estimate (-t)
    assert np.asarray(a[2].y, dtype=float)[-1] == pytest.approx(0.1)
    assert np.asarray(b[2].y, dtype=float)[-1] == pytest.approx(-1.0)
    assert "sonar estimate" in b[2].hovertemplate
    # thrust: the largest |T_i| = |-3 t| = 3 at t = 1
    assert np.asarray(a[3].y, dtype=float)[-1] == pytest.approx(3.0)
    # one legend entry per run, its four traces in one group, one colour
    assert [tr.showlegend for tr in a] == [True, False, False, False]
    assert {tr.legendgroup for tr in a} == {"run-a"} and len({tr.line.color for tr in a}) == 1
    assert a[0].line.color != b[0].line.color
    assert fig.layout.xaxis4.title.text == "time since arrival within 2 deg (s)"


def test_unaligned_runs_are_left_out_and_one_thruster_can_be_chosen() -> None:
    runs = [_run("a", 0.0), _run("never", None, reason="never within 2 deg")]
    fig = pc.compare_figure(runs, Alignment("arrival"), thrust="T2")
    assert {tr.name for tr in fig.data} == {"a"}
    assert np.asarray(_traces(fig, "a")[3].y, dtype=float)[-1] == pytest.approx(-3.0)
    assert fig.layout.title.text.startswith("1 runs")
    with pytest.raises(ValueError, match="unknown thrust choice"):
        pc.thrust_series(runs[0].thrusters, "T9")


def test_x_range_cuts_every_trace() -> None:
    fig = pc.compare_figure([_run("a", 0.0)], Alignment("time"), x_range=(0.2, 0.5))
    for tr in fig.data:
        x = np.asarray(tr.x, dtype=float)
        assert x.min() >= 0.2 - 1e-6 and x.max() <= 0.5 + 1e-6
    assert list(fig.layout.xaxis.range) == [0.2, 0.5]


def test_events_of_every_run_share_one_legend_entry_per_kind() -> None:
    runs = []
    for name, origin in (("a", 0.0), ("b", 0.4)):
        r = _run(name, origin)
        ev = EventSet(r.axis.path, (Event("target", "target 5 deg", 0.6), Event("gap", "no compass", 0.7, 0.8)))
        runs.append(pc.CompareRun(r.name, r.axis, r.deviation, r.plan, r.ground_truth, r.thrusters, ev))
    fig = pc.compare_figure(runs, Alignment("arrival"), event_kinds=("target", "gap"))
    targets = [s for s in fig.layout.shapes if s.legendgroup == "event-target"]
    # each run's target change on its own aligned x: 0.6 - 0 and 0.6 - 0.4
    assert sorted(s.x0 for s in targets) == pytest.approx([0.2, 0.6])
    assert [s.showlegend for s in targets] == [True, False] and targets[0].name == "target change"
    assert not any(s.legendgroup == "event-gap" and s.showlegend for s in targets)
    assert sum(bool(s.showlegend) for s in fig.layout.shapes if s.legendgroup == "event-gap") == 1


def test_ten_one_hour_runs_stay_under_the_budget() -> None:
    n = 72_000  # an hour of 20 Hz compass readings
    runs = [_run(f"run{i:02d}", float(i), n) for i in range(10)]
    fig = pc.compare_figure(runs, Alignment("arrival"))
    per = pc.points_per_trace(40)
    assert per == 1200 and all(len(tr.x) <= per for tr in fig.data)
    assert figure_bytes([fig]) < 2_000_000
    assert pc.points_per_trace(4) == 2000 and pc.points_per_trace(1000) == pc.MIN_POINTS


def test_settings_diff_keeps_only_what_differs() -> None:
    a = {"pid.kp": 0.53, "pid.ki": 0.4, "cruise_surge_n": 20.0, "planner.rule": "geometric"}
    b = {"pid.kp": 0.6, "pid.ki": 0.4, "cruise_surge_n": 20, "planner.rule": "geometric"}  # 20 == 20.0
    c: dict[str, object] = {}  # a log that records no settings
    diff = pc.settings_diff({"a": a, "b": b, "c": c})
    assert diff.to_dict("records") == [
        {"setting": "cruise_surge_n", "a": "20", "b": "20", "c": "(not set)"},
        {"setting": "pid.ki", "a": "0.4", "b": "0.4", "c": "(not set)"},
        {"setting": "pid.kp", "a": "0.53", "b": "0.6", "c": "(not set)"},
        {"setting": "planner.rule", "a": "geometric", "b": "geometric", "c": "(not set)"},
    ]
    assert pc.settings_diff({"a": a, "b": dict(b, **{"pid.kp": 0.53})}).empty
    assert list(pc.settings_diff({"a": a, "b": b}).columns) == ["setting", "a", "b"]
    assert pc.settings_diff({"a": {"X": 0.30000001192092896}, "b": {}})["a"].tolist() == ["0.3"]


def test_ten_runs_are_told_apart_by_colour_then_dash() -> None:
    styles = [pc.run_style(i) for i in range(10)]
    assert len({s["color"] for s in styles[:8]}) == 8 and all(s["dash"] == "solid" for s in styles[:8])
    assert [(s["color"], s["dash"]) for s in styles[8:]] == [(pc.RUN_COLOURS[0], "dash"), (pc.RUN_COLOURS[1], "dash")]


def test_x_extent_spans_the_aligned_runs() -> None:
    # a: t 0..1 s shifted by 0.3 -> -0.3..0.7; b: 0..1 shifted by -0.5 -> 0.5..1.5; the unaligned run is left out
    runs = [_run("a", 0.3), _run("b", -0.5), _run("never", None, reason="never within 2 deg")]
    assert pc.x_extent(runs) == pytest.approx((-0.3, 1.5))
    assert pc.x_extent(runs[2:]) is None
