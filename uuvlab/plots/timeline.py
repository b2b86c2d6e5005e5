"""The Mission page's main figure: heading, deviation, alpha3 and lateral offset on one time axis.

One figure instead of four: one SVG to lay out, one toolbar, one zoom that
moves every row (shared x axis). A row is drawn only where the log has its
data (a log without sonar has no alpha3 and no sonar offset: those rows are
left out, and ``timeline_rows`` says which are there so the page can say
which are not). ``histogram_figure`` is the mission module's, re-exported so
the page's figures come from here.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from .downsample import DEFAULT_POINTS
from .layout import apply_layout, band_y, mark_x
from .mission import (
    BAND_DEG,
    alpha3_traces,
    deviation_traces,
    fig_ref,
    has_points,
    heading_traces,
    histogram_figure,
    lateral_traces,
    sonar_offsets,
)

#: row name -> (subplot title, y axis title with unit); the paper's figure number, where it has one.
ROWS: dict[str, tuple[str, str, str]] = {
    "heading": ("Heading vs target", "heading (deg)", "16"),
    "deviation": ("Heading deviation e_h", "e_h (deg)", ""),
    "alpha3": ("Planner deflection alpha3", "alpha3 (deg)", "17"),
    "offset": ("Lateral offset from the tunnel axis", "offset (m, + right)", ""),
}
ROW_HEIGHT_PX = 210


def timeline_rows(deviation: pd.DataFrame, plan: pd.DataFrame, ground_truth: pd.DataFrame) -> list[str]:
    """The rows of ``ROWS`` this log has data for, in order."""
    rows = []
    if has_points(deviation, "deviation_deg"):
        rows += ["heading", "deviation"]
    if has_points(plan, "alpha3_deg"):
        rows.append("alpha3")
    if has_points(sonar_offsets(plan), "lateral_offset_m") or has_points(ground_truth, "lateral_offset_m"):
        rows.append("offset")
    return rows


def timeline_figure(
    deviation: pd.DataFrame,
    plan: pd.DataFrame,
    ground_truth: pd.DataFrame,
    t0: float | None = None,
    t1: float | None = None,
    *,
    max_points: int = DEFAULT_POINTS,
    window_start_s: float | None = None,
    band_deg: float = BAND_DEG,
    band_m: float = 0.1,
    paper: bool = False,
) -> go.Figure | None:
    """The rows of ``timeline_rows`` in one figure over a shared time axis; None when it has none."""
    rows = timeline_rows(deviation, plan, ground_truth)
    if not rows:
        return None
    traces: dict[str, Callable[[], list[go.Scatter | go.Scattergl]]] = {
        "heading": lambda: heading_traces(deviation, t0, t1, max_points),
        "deviation": lambda: deviation_traces(deviation, t0, t1, max_points),
        "alpha3": lambda: alpha3_traces(plan, t0, t1, max_points),
        "offset": lambda: lateral_traces(plan, ground_truth, t0, t1, max_points),
    }
    titles = [ROWS[r][0] + fig_ref(paper, ROWS[r][2]) for r in rows]
    if "deviation" in rows:
        titles[rows.index("deviation")] += f" (band +-{band_deg:g} deg)"
    if "offset" in rows:
        titles[rows.index("offset")] += f" (band +-{band_m:g} m)"
    fig = make_subplots(
        rows=len(rows), cols=1, shared_xaxes=True, vertical_spacing=0.26 / len(rows), subplot_titles=titles
    )
    for k, name in enumerate(rows, start=1):
        for tr in traces[name]():
            fig.add_trace(tr, row=k, col=1)
        fig.update_yaxes(title_text=ROWS[name][1], row=k, col=1)
    _bands(fig, rows, band_deg, band_m)
    if window_start_s is not None and np.isfinite(window_start_s):
        mark_x(fig, float(window_start_s))
    apply_layout(fig, "Heading and plan over time (dashed: window start)")
    fig.update_layout(height=110 + ROW_HEIGHT_PX * len(rows))
    fig.update_annotations(x=0, xanchor="left", font_size=13)  # subplot titles on the left, clear of the toolbar
    fig.update_xaxes(title_text="time (s)", row=len(rows), col=1)
    if t0 is not None and t1 is not None:
        fig.update_xaxes(range=[t0, t1])
    return fig


def _bands(fig: go.Figure, rows: list[str], band_deg: float, band_m: float) -> None:
    """The +-band of the deviation and of the lateral offset, shaded on their rows."""
    for name, half in (("deviation", band_deg), ("offset", band_m)):
        if name in rows:
            row = rows.index(name) + 1
            band_y(fig, -half, half, row)


__all__ = ["ROWS", "histogram_figure", "timeline_figure", "timeline_rows"]
