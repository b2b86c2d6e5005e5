"""Figures of the Mission page: one run's deviation dashboard (the paper's Figs. 4, 12, 15-17).

Every builder takes the MissionLog tables (or a RunScore's series), the
visible time range ``t0``/``t1`` (None: all) and a point budget per trace,
and returns a ``plotly.graph_objects.Figure`` of traces downsampled to the
visible window (``downsample.visible``). Traces are SVG ``Scatter``: a few
thousand points draw fast in SVG, and every WebGL figure takes one of the
browser's ~16 WebGL contexts (a long page loses its first plots). Only a
trace that really holds more than ``GL_POINTS`` points is WebGL.

``timeline_figure`` is the page's main figure: heading, deviation, alpha3
and lateral offset on one shared time axis, each row only where the log
has its data. ``paper=True`` names the paper's figure numbers in titles
(only beside uuvlab's own runs: on a foreign log they mean nothing).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from uuvlab.logs.units import NEWTONS, thrust_label
from uuvlab.onboard import PROBES

from .downsample import DEFAULT_POINTS, visible
from .layout import ALPHA3, BAND, GREY, MARK, MEASURED, OKABE_ITO, RERUN, TARGET, apply_layout

BAND_DEG = 2.0
#: Above this many points a trace is drawn with WebGL (SVG slows down past a few thousand).
GL_POINTS = 5000
PROBE_COLOURS = {
    "bow_right": OKABE_ITO["vermillion"],
    "stern_right": OKABE_ITO["orange"],
    "bow_left": OKABE_ITO["blue"],
    "stern_left": OKABE_ITO["sky_blue"],
}
THRUST_COLOURS = (OKABE_ITO["blue"], OKABE_ITO["orange"], OKABE_ITO["bluish_green"], OKABE_ITO["reddish_purple"])
YAW_MOMENT = OKABE_ITO["vermillion"]


def trace(
    df: pd.DataFrame,
    col: str,
    name: str,
    t0: float | None,
    t1: float | None,
    max_points: int = DEFAULT_POINTS,
    *,
    x_col: str = "t_s",
    method: str = "minmax",
    **kw: Any,
) -> go.Scatter | go.Scattergl:
    """One line of ``df[col]`` over ``df[x_col]``, cut to the window and downsampled (``xy_trace``)."""
    if df.empty:
        return go.Scatter(x=[], y=[], name=name, mode="lines", **kw)
    t = df["t_s"].to_numpy(dtype=float)
    y = df[col].to_numpy(dtype=float)
    idx = visible(t, y, t0, t1, max_points, method)
    x = df[x_col].to_numpy(dtype=float)[idx]
    kw.setdefault("mode", "lines")
    return xy_trace(x.astype(np.float32), y[idx].astype(np.float32), name, **kw)


def xy_trace(x: np.ndarray, y: np.ndarray, name: str, **kw: Any) -> go.Scatter | go.Scattergl:
    """An SVG ``Scatter`` of x, y; WebGL only for more than ``GL_POINTS`` points."""
    kind = go.Scattergl if len(x) > GL_POINTS else go.Scatter
    return kind(x=x, y=y, name=name, **kw)


def has_points(df: pd.DataFrame, col: str) -> bool:
    """True when ``df`` has at least one finite value in ``col``."""
    return not df.empty and col in df and bool(np.isfinite(pd.to_numeric(df[col], errors="coerce")).any())


def _finish(
    fig: go.Figure, title: str, y_title: str, t0: float | None, t1: float | None, x_title: str = "time (s)"
) -> go.Figure:
    apply_layout(fig, title)
    fig.update_yaxes(title_text=y_title)
    fig.update_xaxes(title_text=x_title)
    if t0 is not None and t1 is not None and x_title == "time (s)":
        fig.update_xaxes(range=[t0, t1])
    return fig


def mark_time(fig: go.Figure, t_s: float | None, text: str, colour: str = MARK) -> go.Figure:
    """A dashed vertical line at ``t_s`` across every subplot (no-op for None)."""
    if t_s is not None and np.isfinite(t_s):
        fig.add_vline(
            x=float(t_s), line_dash="dash", line_color=colour, annotation_text=text, annotation_position="top right"
        )
    return fig


def fig_ref(paper: bool, number: str) -> str:
    """`` (Fig. n)`` of the paper, only for uuvlab's own runs (``paper``)."""
    return f" (Fig. {number})" if paper and number else ""


def heading_traces(
    deviation: pd.DataFrame, t0: float | None, t1: float | None, max_points: int = DEFAULT_POINTS
) -> list[go.Scatter | go.Scattergl]:
    """Target and compass heading; the heading drawn as target + deviation (no 0 <-> 360 jumps near north)."""
    df = deviation.assign(heading_unwrapped_deg=deviation["target_deg"] + deviation["deviation_deg"])
    return [
        trace(df, "target_deg", "target heading", t0, t1, max_points, line=dict(color=TARGET, dash="dash")),
        trace(df, "heading_unwrapped_deg", "compass heading", t0, t1, max_points, line=dict(color=MEASURED)),
    ]


def heading_only_figure(
    heading: pd.DataFrame, t0: float | None = None, t1: float | None = None, max_points: int = DEFAULT_POINTS
) -> go.Figure:
    """The compass heading alone, for a log that records no target (no deviation to draw)."""
    fig = go.Figure([trace(heading, "heading_deg", "compass heading", t0, t1, max_points, line=dict(color=MEASURED))])
    return _finish(fig, "Compass heading (the log records no target)", "heading (deg)", t0, t1)


def heading_figure(
    deviation: pd.DataFrame,
    t0: float | None = None,
    t1: float | None = None,
    max_points: int = DEFAULT_POINTS,
    window_start_s: float | None = None,
    paper: bool = False,
) -> go.Figure:
    """Heading vs target over time (Fig. 16), from a RunScore's deviation series."""
    fig = go.Figure(heading_traces(deviation, t0, t1, max_points))
    mark_time(fig, window_start_s, "window start", GREY)
    return _finish(fig, "Heading vs target" + fig_ref(paper, "16"), "heading (deg)", t0, t1)


def deviation_traces(
    deviation: pd.DataFrame, t0: float | None, t1: float | None, max_points: int = DEFAULT_POINTS
) -> list[go.Scatter | go.Scattergl]:
    """The heading deviation e_h over time."""
    return [trace(deviation, "deviation_deg", "deviation e_h", t0, t1, max_points, line=dict(color=MEASURED))]


def histogram_bar(deviation: pd.DataFrame, t0: float | None = None, t1: float | None = None) -> go.Bar | None:
    """The histogram of the evaluation window's deviation samples in the visible range (None: no sample).

    Bins are computed here (not in the browser) so the figure stays small for long logs.
    """
    sel = deviation[deviation["in_window"].astype(bool)] if "in_window" in deviation else deviation
    t = sel["t_s"].to_numpy(dtype=float)
    e = sel["deviation_deg"].to_numpy(dtype=float)
    keep = np.isfinite(e) & (t >= (t0 if t0 is not None else -np.inf)) & (t <= (t1 if t1 is not None else np.inf))
    e = e[keep]
    if not e.size:
        return None
    counts, edges = np.histogram(e, bins=min(60, max(10, int(np.sqrt(e.size)))))
    mids = ((edges[:-1] + edges[1:]) / 2).astype(np.float32)
    width = float(edges[1] - edges[0])
    return go.Bar(x=mids, y=counts, width=width, name="samples", marker_color=MEASURED, showlegend=False)


def histogram_figure(
    deviation: pd.DataFrame, t0: float | None = None, t1: float | None = None, band_deg: float = BAND_DEG
) -> go.Figure:
    """Histogram of the deviation over the evaluation window (in the visible range), the band shaded."""
    bar = histogram_bar(deviation, t0, t1)
    fig = go.Figure([] if bar is None else [bar])
    fig.add_vrect(x0=-band_deg, x1=band_deg, fillcolor=BAND, opacity=0.12, line_width=0)
    apply_layout(fig, f"Deviation over the evaluation window (band +-{band_deg:g} deg shaded)")
    fig.update_xaxes(title_text="deviation e_h (deg)")
    fig.update_yaxes(title_text="samples")
    return fig


def deviation_figure(
    deviation: pd.DataFrame,
    t0: float | None = None,
    t1: float | None = None,
    max_points: int = DEFAULT_POINTS,
    band_deg: float = BAND_DEG,
    window_start_s: float | None = None,
) -> go.Figure:
    """Heading deviation e_h with the +-band (left) and its histogram over the window (right)."""
    fig = make_subplots(rows=1, cols=2, column_widths=[0.72, 0.28], horizontal_spacing=0.1)
    for tr in deviation_traces(deviation, t0, t1, max_points):
        fig.add_trace(tr, row=1, col=1)
    fig.add_hrect(y0=-band_deg, y1=band_deg, fillcolor=BAND, opacity=0.12, line_width=0, row=1, col=1)
    bar = histogram_bar(deviation, t0, t1)
    if bar is not None:
        fig.add_trace(bar, row=1, col=2)
    fig.add_vrect(x0=-band_deg, x1=band_deg, fillcolor=BAND, opacity=0.12, line_width=0, row=1, col=2)
    if window_start_s is not None:
        fig.add_vline(x=window_start_s, line_dash="dash", line_color=GREY, row=1, col=1)
    apply_layout(fig, f"Heading deviation e_h (band +-{band_deg:g} deg) and its histogram over the window")
    fig.update_xaxes(title_text="time (s)", row=1, col=1)
    fig.update_xaxes(title_text="deviation in window (deg)", row=1, col=2)
    fig.update_yaxes(title_text="deviation (deg)", row=1, col=1)
    fig.update_yaxes(title_text="samples", row=1, col=2)
    if t0 is not None and t1 is not None:
        fig.update_xaxes(range=[t0, t1], row=1, col=1)
    return fig


def alpha3_traces(
    plan: pd.DataFrame,
    t0: float | None,
    t1: float | None,
    max_points: int = DEFAULT_POINTS,
    rerun_plan: pd.DataFrame | None = None,
) -> list[go.Scatter | go.Scattergl]:
    """The planner's deflection alpha3, re-run alongside when given."""
    data = [trace(plan, "alpha3_deg", "alpha3 (recorded)", t0, t1, max_points, line=dict(color=ALPHA3))]
    if rerun_plan is not None:
        data.append(
            trace(rerun_plan, "alpha3_deg", "alpha3 (re-run)", t0, t1, max_points, line=dict(color=RERUN, dash="dash"))
        )
    return data


def alpha3_figure(
    plan: pd.DataFrame,
    t0: float | None = None,
    t1: float | None = None,
    max_points: int = DEFAULT_POINTS,
    rerun_plan: pd.DataFrame | None = None,
    paper: bool = False,
) -> go.Figure:
    """The planner's deflection alpha3 over time (Fig. 17), re-run alongside when given."""
    fig = go.Figure(alpha3_traces(plan, t0, t1, max_points, rerun_plan))
    return _finish(fig, "Planner deflection alpha3" + fig_ref(paper, "17"), "alpha3 (deg)", t0, t1)


def ranges_figure(
    ranges: pd.DataFrame,
    t0: float | None = None,
    t1: float | None = None,
    max_points: int = DEFAULT_POINTS,
    paper: bool = False,
) -> go.Figure:
    """The probe ranges over time (Fig. 15): the probes that have readings."""
    data = []
    for p in PROBES:
        rows = ranges[ranges["probe"] == p] if not ranges.empty else ranges
        if has_points(rows, "range_m"):
            data.append(
                trace(rows, "range_m", p.replace("_", " "), t0, t1, max_points, line=dict(color=PROBE_COLOURS[p]))
            )
    return _finish(go.Figure(data), "Ultrasonic probe ranges" + fig_ref(paper, "15"), "range (m)", t0, t1)


def sonar_offsets(plan: pd.DataFrame) -> pd.DataFrame:
    """The plans whose lateral offset comes from the sonar (status OK or ONE_SIDE)."""
    return plan[plan["status"].isin(("OK", "ONE_SIDE"))] if not plan.empty else plan


def lateral_traces(
    plan: pd.DataFrame,
    ground_truth: pd.DataFrame,
    t0: float | None,
    t1: float | None,
    max_points: int = DEFAULT_POINTS,
) -> list[go.Scatter | go.Scattergl]:
    """Lateral offset from the tunnel axis (+ right): from the sonar plans, and ground truth when simulated."""
    good = sonar_offsets(plan)
    data = []
    if has_points(good, "lateral_offset_m"):
        data.append(
            trace(good, "lateral_offset_m", "offset from sonar (plans)", t0, t1, max_points, line=dict(color=MEASURED))
        )
    if has_points(ground_truth, "lateral_offset_m"):
        data.append(
            trace(
                ground_truth,
                "lateral_offset_m",
                "offset, ground truth (sim)",
                t0,
                t1,
                max_points,
                line=dict(color=TARGET, dash="dash"),
            )
        )
    return data


def lateral_figure(
    plan: pd.DataFrame,
    ground_truth: pd.DataFrame,
    t0: float | None = None,
    t1: float | None = None,
    max_points: int = DEFAULT_POINTS,
    band_m: float = 0.1,
) -> go.Figure:
    """Lateral offset from the tunnel axis (+ right): from the sonar plans, and ground truth when simulated."""
    fig = go.Figure(lateral_traces(plan, ground_truth, t0, t1, max_points))
    fig.add_hrect(y0=-band_m, y1=band_m, fillcolor=BAND, opacity=0.12, line_width=0)
    return _finish(fig, f"Lateral offset (band +-{band_m:g} m)", "offset (m, + right)", t0, t1)


def path_figure(
    ground_truth: pd.DataFrame,
    half_width_m: float | None,
    t0: float | None = None,
    t1: float | None = None,
    max_points: int = DEFAULT_POINTS,
    paper: bool = False,
) -> go.Figure:
    """The simulated path in the tunnel (Fig. 12): lateral offset along the tunnel, walls at +-R."""
    fig = go.Figure(
        [
            trace(
                ground_truth,
                "lateral_offset_m",
                "path (ground truth)",
                t0,
                t1,
                max_points,
                x_col="station_m",
                line=dict(color=MEASURED),
            )
        ]
    )
    fig.add_hline(y=0.0, line_dash="dot", line_color=GREY, annotation_text="tunnel axis")
    if half_width_m:
        for y in (-half_width_m, half_width_m):
            fig.add_hline(y=y, line_color=OKABE_ITO["black"], line_width=3)
        fig.update_yaxes(range=[-1.1 * half_width_m, 1.1 * half_width_m])
    return _finish(
        fig,
        "Path in the tunnel, simulated runs" + fig_ref(paper, "12"),
        "offset from axis (m, + right)",
        None,
        None,
        x_title="distance along the tunnel (m)",
    )


def thrust_figure(
    control: pd.DataFrame,
    thrusters: pd.DataFrame,
    t0: float | None = None,
    t1: float | None = None,
    max_points: int = DEFAULT_POINTS,
    max_thrust_n: float | None = None,
    paper: bool = False,
    thrust_unit: str = NEWTONS,
) -> go.Figure:
    """Yaw moment (top, when recorded) and the four thrusts (bottom) with saturated commands marked (Fig. 4).

    A log without a recorded yaw moment (thruster outputs only, e.g. ArduSub's RCOU) gets the
    thrust row alone, never an empty subplot; a thruster without readings gets no trace.
    ``thrust_unit`` (``MissionLog.thrust_unit``) names the axis; the allocator's limit
    ``max_thrust_n`` is drawn on thrusts in newtons only.
    """
    commands = thrust_unit != NEWTONS
    rows = 2 if has_points(control, "yaw_moment_nm") else 1
    fig = make_subplots(rows=rows, cols=1, shared_xaxes=True, vertical_spacing=0.1)
    if rows == 2:
        fig.add_trace(
            trace(control, "yaw_moment_nm", "yaw moment", t0, t1, max_points, line=dict(color=YAW_MOMENT)), 1, 1
        )
        fig.update_yaxes(title_text="yaw moment (N·m)", row=1, col=1)
    for k in range(4):
        if has_points(thrusters, f"t{k + 1}_n"):
            tr = trace(thrusters, f"t{k + 1}_n", f"T{k + 1}", t0, t1, max_points, line=dict(color=THRUST_COLOURS[k]))
            fig.add_trace(tr, row=rows, col=1)
    flags = [c for c in ("saturated", "yaw_saturated") if c in thrusters]
    if flags and not thrusters.empty:
        sat = thrusters[thrusters[flags].astype(bool).any(axis=1)]
        if not sat.empty:
            sat = sat.assign(peak_n=sat[[f"t{k + 1}_n" for k in range(4)]].abs().max(axis=1).to_numpy())
            marks = dict(symbol="x", color=OKABE_ITO["black"], size=6)
            tr = trace(sat, "peak_n", "saturated", t0, t1, max_points // 4, mode="markers", marker=marks)
            fig.add_trace(tr, row=rows, col=1)
    if max_thrust_n and not commands:
        for y in (-max_thrust_n, max_thrust_n):
            fig.add_hline(y=y, line_dash="dot", line_color=GREY, row=rows, col=1)
    what = "thrust commands" if commands else "thrusts"
    title = (f"Yaw moment and {what}" if rows == 2 else what.capitalize()) + " T1..T4, x = saturated command"
    apply_layout(fig, title + fig_ref(paper, "4"), height=480 if rows == 2 else 340)
    fig.update_yaxes(title_text=thrust_label(thrust_unit), row=rows, col=1)
    fig.update_xaxes(title_text="time (s)", row=rows, col=1)
    if t0 is not None and t1 is not None:
        fig.update_xaxes(range=[t0, t1])
    return fig


def figure_bytes(figs: Sequence[go.Figure]) -> int:
    """Size of the figures' JSON as sent to the browser."""
    return sum(len(f.to_json().encode()) for f in figs)
