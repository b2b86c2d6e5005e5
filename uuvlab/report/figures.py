"""The report's figures: the Mission page's builders (``uuvlab.plots``), drawn as SVG.

The dashboard draws WebGL traces (``Scattergl``); a report is printed to PDF and
opened in whatever browser its reader has, where WebGL canvases print blank and a
page may hold only so many WebGL contexts. The same traces are drawn as SVG
(``Scatter``) here: the builders downsample to ``DEFAULT_POINTS`` per trace, so SVG
stays light.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import plotly.graph_objects as go

from uuvlab.plots import mission as mfigs
from uuvlab.plots import replay as rfigs

if TYPE_CHECKING:
    from .content import RunContent


def as_svg(fig: go.Figure) -> go.Figure:
    """``fig`` with every ``Scattergl`` trace redrawn as the same ``Scatter`` (SVG)."""
    traces = []
    for t in fig.data:
        if t.type == "scattergl":
            spec = t.to_plotly_json()
            spec.pop("type", None)
            traces.append(go.Scatter(**spec))
        else:
            traces.append(t)
    return go.Figure(data=traces, layout=fig.layout)


def mission_figures(run: RunContent) -> list[go.Figure]:
    """The Mission page's figures of ``run`` over the whole log (heading, deviation, alpha3,
    probe ranges, lateral offset, path when simulated, thrusts); those without data are left out."""
    log, dev = run.log, run.score.deviation
    ws0 = run.score.figures["window_start_s"]
    cfg = log.controller_config()
    figs = [
        mfigs.heading_figure(dev, window_start_s=ws0),
        mfigs.deviation_figure(dev, window_start_s=ws0),
        mfigs.alpha3_figure(log.plan, rerun_plan=None if run.replay is None else run.replay.plan),
        mfigs.ranges_figure(log.ranges),
        mfigs.lateral_figure(log.plan, log.ground_truth),
    ]
    if not log.ground_truth.empty:
        figs.append(mfigs.path_figure(log.ground_truth, None if cfg is None else cfg.planner.tunnel_half_width_m))
    figs.append(
        mfigs.thrust_figure(
            log.control, log.thrusters, max_thrust_n=None if cfg is None else cfg.allocator.max_thrust_n
        )
    )
    return [as_svg(f) for f in figs if has_data(f)]


def has_data(fig: go.Figure) -> bool:
    """True when a trace of ``fig`` holds a point (a log without sonar, an ArduSub dive, gets no
    empty probe-range plot)."""
    return any(t.x is not None and len(t.x) > 0 for t in fig.data if hasattr(t, "x"))


def divergence_figure(run: RunContent) -> go.Figure | None:
    """Recorded vs re-run of the signal that diverged first (None when nothing diverged)."""
    d = None if run.replay is None else run.replay.first_divergence
    if run.replay is None or d is None:
        return None
    aligned = run.replay.aligned.get(d.table)
    if aligned is None or aligned.empty:
        return None
    return as_svg(rfigs.overlay_figure(aligned, f"{d.table}.{d.signal}", d.t_s))


def compare_figure(runs: Sequence[RunContent]) -> go.Figure:
    """The Compare view's figure of the runs (e_h, alpha3, lateral offset, thrust), by time from each start."""
    from uuvlab.metrics.align import Alignment, align_run
    from uuvlab.plots.compare import CompareRun
    from uuvlab.plots.compare import compare_figure as overlay

    alignment = Alignment("time")
    shown = [
        CompareRun(
            r.name, align_run(r.log, alignment), r.score.deviation, r.log.plan, r.log.ground_truth, r.log.thrusters
        )
        for r in runs
    ]
    return as_svg(overlay(shown, alignment))
