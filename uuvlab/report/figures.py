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


def own_run(run: RunContent) -> bool:
    """True for a run of uuvlab's own vehicle code (its controller config is in the log): only there
    do the paper's figure numbers and Table 6 mean something (the dashboard's rule, ``appkit.own_run``)."""
    return run.log.controller_config() is not None


def mission_figures(run: RunContent) -> list[go.Figure]:
    """The Mission page's figures of ``run`` over the whole log, with its events marked: the main
    figure (heading, deviation, alpha3, lateral offset on one time axis), then the deviation
    histogram, probe ranges, thrusts and the path in the tunnel; those without data are left out."""
    from uuvlab.metrics.events import mission_events
    from uuvlab.plots.events import with_events

    log, dev, f = run.log, run.score.deviation, run.score.figures
    paper, cfg = own_run(run), log.controller_config()
    first = None if run.replay is None else run.replay.first_divergence
    events = mission_events(
        log, window=(f["window_start_s"], f["window_end_s"]), divergence=first, excluded=run.score.excluded
    )
    timeline = with_events("uuvlab.plots.timeline", events)
    figs = with_events("uuvlab.plots.mission", events)
    main = timeline.timeline_figure(dev, log.plan, log.ground_truth, window_start_s=f["window_start_s"], paper=paper)
    drawn = [main] if main is not None else []
    if main is not None:
        drawn.append(figs.histogram_figure(dev))
    if mfigs.has_points(log.ranges, "range_m"):
        drawn.append(figs.ranges_figure(log.ranges, paper=paper))
    if mfigs.has_points(log.thrusters, "t1_n"):
        max_n = None if cfg is None else cfg.allocator.max_thrust_n
        drawn.append(
            figs.thrust_figure(log.control, log.thrusters, max_thrust_n=max_n, paper=paper, thrust_unit=log.thrust_unit)
        )
    if mfigs.has_points(log.ground_truth, "lateral_offset_m"):
        half = None if cfg is None else cfg.planner.tunnel_half_width_m
        drawn.append(figs.path_figure(log.ground_truth, half, paper=paper))
    return [as_svg(fig) for fig in drawn if has_data(fig)]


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
            r.name,
            align_run(r.log, alignment),
            r.score.deviation,
            r.log.plan,
            r.log.ground_truth,
            r.log.thrusters,
            thrust_unit=r.log.thrust_unit,
        )
        for r in runs
    ]
    return as_svg(overlay(shown, alignment))
