"""Event markers and spans on a figure: where each lands, one legend entry per kind, toggling, budgets."""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go
import pytest

from uuvlab.metrics.events import Event, EventSet
from uuvlab.plots import events as pev


def _fig() -> go.Figure:
    return go.Figure(go.Scatter(x=[0.0, 10.0], y=[0.0, 1.0]))


def _by_group(fig: go.Figure) -> dict[str, list]:
    out: dict[str, list] = {}
    for s in fig.layout.shapes:
        out.setdefault(s.legendgroup, []).append(s)
    return out


def test_instants_are_lines_and_spans_are_rects_across_the_figure() -> None:
    es = EventSet(
        "/run.bag",
        (
            Event("target", "target 10 deg", 2.0),
            Event("target", "target 20 deg", 4.0),
            Event("status", "ONE_SIDE", 3.0, 5.5),
        ),
    )
    groups = _by_group(pev.add_events(_fig(), es))
    lines = groups["event-target"]
    assert [(s.type, s.x0, s.x1) for s in lines] == [("line", 2.0, 2.0), ("line", 4.0, 4.0)]
    (rect,) = groups["event-status"]
    assert (rect.type, rect.x0, rect.x1, rect.yref, rect.y0, rect.y1) == ("rect", 3.0, 5.5, "paper", 0, 1)
    # one legend entry per kind, named with its count; the others of the group follow its toggle
    assert [s.showlegend for s in lines] == [True, False]
    assert lines[0].name == "target change (2)" and rect.name == "planner ONE_SIDE / NO_WALLS (1)"


def test_hidden_kinds_start_legend_only_and_kinds_filter() -> None:
    es = [Event("saturation", "saturated", 1.0, 2.0), Event("gap", "no compass", 3.0, 4.0)]
    groups = _by_group(pev.add_events(_fig(), es))
    assert groups["event-saturation"][0].visible == "legendonly"  # saturation flickers: hidden at first
    assert groups["event-gap"][0].visible is True
    only_gaps = pev.add_events(_fig(), es, kinds=("gap",), hidden=("gap",))
    assert [(s.legendgroup, s.visible) for s in only_gaps.layout.shapes] == [("event-gap", "legendonly")]


def test_x_of_moves_events_onto_an_aligned_axis_and_drops_unmapped_ones() -> None:
    es = [Event("target", "t", 5.0), Event("window", "w", 4.0, 9.0), Event("mode", "m", 99.0)]

    def x_of(t: np.ndarray) -> np.ndarray:
        return np.where(np.asarray(t) < 50, np.asarray(t) - 4.0, np.nan)  # arrival at 4 s; nothing past 50 s

    fig = pev.add_events(_fig(), es, x_of=x_of)
    assert sorted((s.legendgroup, s.x0, s.x1) for s in fig.layout.shapes) == [
        ("event-target", 1.0, 1.0),
        ("event-window", 0.0, 5.0),
    ]


def test_many_spans_are_joined_to_the_budget_keeping_the_widest_separations() -> None:
    spans = [(0.0, 0.1), (0.2, 0.3), (5.0, 5.1), (5.15, 5.2)]
    # three spans allowed: the two closest neighbours (5.1 -> 5.15) are joined
    assert pev._merge_spans(spans, 3) == [(0.0, 0.1), (0.2, 0.3), (5.0, 5.2)]
    flicker = [Event("saturation", "saturated", float(i), i + 0.5) for i in range(1000)]
    fig = pev.add_events(_fig(), flicker)
    rects = fig.layout.shapes
    assert len(rects) == pev.MAX_PER_KIND
    assert rects[0].x0 == 0.0 and max(s.x1 for s in rects) == 999.5  # still covers the whole stretch


def test_with_events_puts_the_events_on_every_time_figure_of_a_module() -> None:
    import pandas as pd

    from uuvlab.plots import mission

    es = EventSet("/run.bag", (Event("target", "target 10 deg", 2.0), Event("gap", "no compass", 3.0, 4.0)))
    figs = pev.with_events(mission, es)
    plan = pd.DataFrame({"t_s": [0.0, 5.0], "alpha3_deg": [1.0, 2.0]})
    alpha3 = figs.alpha3_figure(plan)
    assert sorted((s.legendgroup, s.x0) for s in alpha3.layout.shapes) == [("event-gap", 3.0), ("event-target", 2.0)]
    # the path is drawn along the tunnel (metres), not over time: no event there
    gt = pd.DataFrame({"t_s": [0.0, 1.0], "station_m": [0.0, 1.0], "lateral_offset_m": [0.0, 0.1]})
    path = figs.path_figure(gt, 3.25)
    assert not [s for s in path.layout.shapes if (s.legendgroup or "").startswith("event-")]
    assert figs.BAND_DEG == mission.BAND_DEG  # other names are the module's own
    assert pev.is_time_figure(alpha3) and not pev.is_time_figure(path)
    by_name = pev.with_events("uuvlab.plots.mission", es).alpha3_figure(plan)
    assert len(by_name.layout.shapes) == 2


def test_a_mode_without_heading_hold_is_a_band_on_the_heading_plot(tmp_path) -> None:
    """The stretches a score left out (an ArduSub MANUAL stretch here, from a DataFlash log written
    by hand) are shaded bands across the timeline's rows, named, shown from the start."""
    from tests.metrics.test_engaged import ALT_HOLD, MANUAL, T0_US, _bin
    from uuvlab.logs import open_log
    from uuvlab.metrics import Window, score_run
    from uuvlab.metrics.events import mission_events
    from uuvlab.plots.timeline import timeline_figure

    modes = [(T0_US - 500, ALT_HOLD), (T0_US + 8_050_000, MANUAL), (T0_US + 14_050_000, ALT_HOLD)]
    path, _, _ = _bin(tmp_path / "hold.BIN", modes)
    log = open_log(path, cache=False)
    s = score_run(log, window=Window.whole())
    events = mission_events(log, excluded=s.excluded)
    fig = timeline_figure(s.deviation, log.plan, log.ground_truth)
    assert fig is not None
    (band,) = _by_group(pev.add_events(fig, events))["event-excluded"]
    # the first MANUAL reading (8.1 s after the first ATT), on the log's axis, which starts at the first MODE record
    start = (T0_US + 8_100_000 - (T0_US - 500)) / 1e6
    assert band.type == "rect" and band.yref == "paper" and band.visible is True
    assert band.x0 == pytest.approx(s.excluded[0].start_s) and band.x1 == pytest.approx(s.excluded[0].end_s)
    assert band.x0 == pytest.approx(start, abs=1e-6) and band.name == "not scored (no heading controller) (1)"
