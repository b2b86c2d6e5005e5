"""Figures of the Mission page: one run's deviation dashboard (the paper's Figs. 4, 12, 15-17).

Every builder takes the MissionLog tables (or a RunScore's series), the
visible time range ``t0``/``t1`` (None: all) and a point budget per trace,
and returns a ``plotly.graph_objects.Figure`` of WebGL traces downsampled
to the visible window (``downsample.visible``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from uuvlab.onboard import PROBES

from .downsample import DEFAULT_POINTS, visible
from .layout import apply_layout

BAND_DEG = 2.0
PROBE_COLOURS = {"bow_right": "#d62728", "stern_right": "#ff7f0e", "bow_left": "#1f77b4", "stern_left": "#17becf"}
THRUST_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd")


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
) -> go.Scattergl:
    """One WebGL line of ``df[col]`` over ``df[x_col]``, cut to the window and downsampled."""
    if df.empty:
        return go.Scattergl(x=[], y=[], name=name, mode="lines", **kw)
    t = df["t_s"].to_numpy(dtype=float)
    y = df[col].to_numpy(dtype=float)
    idx = visible(t, y, t0, t1, max_points, method)
    x = df[x_col].to_numpy(dtype=float)[idx]
    kw.setdefault("mode", "lines")
    return go.Scattergl(x=x.astype(np.float32), y=y[idx].astype(np.float32), name=name, **kw)


def _finish(
    fig: go.Figure, title: str, y_title: str, t0: float | None, t1: float | None, x_title: str = "time (s)"
) -> go.Figure:
    apply_layout(fig, title)
    fig.update_yaxes(title_text=y_title)
    fig.update_xaxes(title_text=x_title)
    if t0 is not None and t1 is not None and x_title == "time (s)":
        fig.update_xaxes(range=[t0, t1])
    return fig


def mark_time(fig: go.Figure, t_s: float | None, text: str, colour: str = "#d62728") -> go.Figure:
    """A dashed vertical line at ``t_s`` across every subplot (no-op for None)."""
    if t_s is not None and np.isfinite(t_s):
        fig.add_vline(
            x=float(t_s), line_dash="dash", line_color=colour, annotation_text=text, annotation_position="top right"
        )
    return fig


def heading_figure(
    deviation: pd.DataFrame,
    t0: float | None = None,
    t1: float | None = None,
    max_points: int = DEFAULT_POINTS,
    window_start_s: float | None = None,
) -> go.Figure:
    """Heading vs target over time (Fig. 16), from a RunScore's deviation series.

    The heading is drawn as target + deviation, so a run around north does
    not jump between 0 and 360 deg.
    """
    df = deviation.assign(heading_unwrapped_deg=deviation["target_deg"] + deviation["deviation_deg"])
    fig = go.Figure(
        [
            trace(df, "target_deg", "target heading", t0, t1, max_points, line=dict(color="#2ca02c", dash="dash")),
            trace(df, "heading_unwrapped_deg", "compass heading", t0, t1, max_points, line=dict(color="#1f77b4")),
        ]
    )
    mark_time(fig, window_start_s, "window start", "#7f7f7f")
    return _finish(fig, "Heading vs target (Fig. 16)", "heading (deg)", t0, t1)


def deviation_figure(
    deviation: pd.DataFrame,
    t0: float | None = None,
    t1: float | None = None,
    max_points: int = DEFAULT_POINTS,
    band_deg: float = BAND_DEG,
    window_start_s: float | None = None,
) -> go.Figure:
    """Heading deviation e_h with the +-band (left) and its histogram over the window (right).

    The histogram counts the samples of the evaluation window that are in the
    visible range; bins are computed here (not in the browser) so the figure
    stays small for long logs.
    """
    fig = make_subplots(rows=1, cols=2, column_widths=[0.75, 0.25], horizontal_spacing=0.07)
    fig.add_trace(
        trace(deviation, "deviation_deg", "deviation e_h", t0, t1, max_points, line=dict(color="#1f77b4")), row=1, col=1
    )
    fig.add_hrect(y0=-band_deg, y1=band_deg, fillcolor="#2ca02c", opacity=0.12, line_width=0, row=1, col=1)
    for y in (-band_deg, band_deg):
        fig.add_hline(y=y, line_dash="dot", line_color="#2ca02c", row=1, col=1)
    sel = deviation
    if "in_window" in sel:
        sel = sel[sel["in_window"].astype(bool)]
    t = sel["t_s"].to_numpy(dtype=float)
    e = sel["deviation_deg"].to_numpy(dtype=float)
    keep = np.isfinite(e) & (t >= (t0 if t0 is not None else -np.inf)) & (t <= (t1 if t1 is not None else np.inf))
    e = e[keep]
    if e.size:
        counts, edges = np.histogram(e, bins=min(60, max(10, int(np.sqrt(e.size)))))
        fig.add_trace(
            go.Bar(
                x=((edges[:-1] + edges[1:]) / 2).astype(np.float32),
                y=counts,
                width=float(edges[1] - edges[0]),
                name="samples",
                marker_color="#1f77b4",
                showlegend=False,
            ),
            row=1,
            col=2,
        )
    fig.add_vrect(x0=-band_deg, x1=band_deg, fillcolor="#2ca02c", opacity=0.12, line_width=0, row=1, col=2)
    if window_start_s is not None:
        fig.add_vline(x=window_start_s, line_dash="dash", line_color="#7f7f7f", row=1, col=1)
    apply_layout(fig, f"Heading deviation e_h (band +-{band_deg:g} deg) and its histogram over the window")
    fig.update_xaxes(title_text="time (s)", row=1, col=1)
    fig.update_xaxes(title_text="deviation in window (deg)", row=1, col=2)
    fig.update_yaxes(title_text="deviation (deg)", row=1, col=1)
    fig.update_yaxes(title_text="samples", row=1, col=2)
    if t0 is not None and t1 is not None:
        fig.update_xaxes(range=[t0, t1], row=1, col=1)
    return fig


def alpha3_figure(
    plan: pd.DataFrame,
    t0: float | None = None,
    t1: float | None = None,
    max_points: int = DEFAULT_POINTS,
    rerun_plan: pd.DataFrame | None = None,
) -> go.Figure:
    """The planner's deflection alpha3 over time (Fig. 17), re-run alongside when given."""
    data = [trace(plan, "alpha3_deg", "alpha3 (recorded)", t0, t1, max_points, line=dict(color="#9467bd"))]
    if rerun_plan is not None:
        data.append(
            trace(
                rerun_plan, "alpha3_deg", "alpha3 (re-run)", t0, t1, max_points, line=dict(color="#ff7f0e", dash="dash")
            )
        )
    return _finish(go.Figure(data), "Planner deflection alpha3 (Fig. 17)", "alpha3 (deg)", t0, t1)


def ranges_figure(
    ranges: pd.DataFrame, t0: float | None = None, t1: float | None = None, max_points: int = DEFAULT_POINTS
) -> go.Figure:
    """The four probe ranges over time (Fig. 15)."""
    data = []
    for p in PROBES:
        rows = ranges[ranges["probe"] == p] if not ranges.empty else ranges
        data.append(trace(rows, "range_m", p.replace("_", " "), t0, t1, max_points, line=dict(color=PROBE_COLOURS[p])))
    return _finish(go.Figure(data), "Ultrasonic probe ranges (Fig. 15)", "range (m)", t0, t1)


def lateral_figure(
    plan: pd.DataFrame,
    ground_truth: pd.DataFrame,
    t0: float | None = None,
    t1: float | None = None,
    max_points: int = DEFAULT_POINTS,
    band_m: float = 0.1,
) -> go.Figure:
    """Lateral offset from the tunnel axis (+ right): from the sonar plans, and ground truth when simulated."""
    good = plan[plan["status"].isin(("OK", "ONE_SIDE"))] if not plan.empty else plan
    data = [trace(good, "lateral_offset_m", "from sonar (plans)", t0, t1, max_points, line=dict(color="#8c564b"))]
    if not ground_truth.empty:
        data.append(
            trace(
                ground_truth,
                "lateral_offset_m",
                "ground truth (sim)",
                t0,
                t1,
                max_points,
                line=dict(color="#2ca02c", dash="dash"),
            )
        )
    fig = go.Figure(data)
    fig.add_hrect(y0=-band_m, y1=band_m, fillcolor="#2ca02c", opacity=0.12, line_width=0)
    return _finish(fig, f"Lateral offset (band +-{band_m:g} m)", "offset (m, + right)", t0, t1)


def path_figure(
    ground_truth: pd.DataFrame,
    half_width_m: float | None,
    t0: float | None = None,
    t1: float | None = None,
    max_points: int = DEFAULT_POINTS,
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
                line=dict(color="#1f77b4"),
            )
        ]
    )
    fig.add_hline(y=0.0, line_dash="dot", line_color="#7f7f7f", annotation_text="tunnel axis")
    if half_width_m:
        for y in (-half_width_m, half_width_m):
            fig.add_hline(y=y, line_color="#444", line_width=3)
        fig.update_yaxes(range=[-1.1 * half_width_m, 1.1 * half_width_m])
    return _finish(
        fig,
        "Path in the tunnel (Fig. 12; simulated runs)",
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
) -> go.Figure:
    """Yaw moment (top) and the four thrusts (bottom) with saturated commands marked (Fig. 4)."""
    fig = make_subplots(
        rows=2,
        cols=1,
        shared_xaxes=True,
        vertical_spacing=0.08,
        subplot_titles=("yaw moment N", "thrusts T1..T4 (x = saturated command)"),
    )
    fig.add_trace(
        trace(control, "yaw_moment_nm", "yaw moment", t0, t1, max_points, line=dict(color="#d62728")), row=1, col=1
    )
    for k in range(4):
        fig.add_trace(
            trace(thrusters, f"t{k + 1}_n", f"T{k + 1}", t0, t1, max_points, line=dict(color=THRUST_COLOURS[k])),
            row=2,
            col=1,
        )
    if not thrusters.empty:
        sat = thrusters[thrusters["saturated"].astype(bool) | thrusters["yaw_saturated"].astype(bool)]
        if not sat.empty:
            peak = sat[[f"t{k + 1}_n" for k in range(4)]].abs().max(axis=1)
            sat = sat.assign(peak_n=peak.to_numpy())
            fig.add_trace(
                trace(
                    sat,
                    "peak_n",
                    "saturated",
                    t0,
                    t1,
                    max_points // 4,
                    mode="markers",
                    marker=dict(symbol="x", color="black", size=6),
                ),
                row=2,
                col=1,
            )
    if max_thrust_n:
        for y in (-max_thrust_n, max_thrust_n):
            fig.add_hline(y=y, line_dash="dot", line_color="#7f7f7f", row=2, col=1)
    apply_layout(fig, "Yaw moment and thrust allocation (Fig. 4)", height=460)
    fig.update_yaxes(title_text="N·m", row=1, col=1)
    fig.update_yaxes(title_text="N", row=2, col=1)
    fig.update_xaxes(title_text="time (s)", row=2, col=1)
    if t0 is not None and t1 is not None:
        fig.update_xaxes(range=[t0, t1])
    return fig


def figure_bytes(figs: Sequence[go.Figure]) -> int:
    """Size of the figures' JSON as sent to the browser."""
    return sum(len(f.to_json().encode()) for f in figs)
