"""Figures of the Campaign page: distributions of the Table 6 figures across runs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from .layout import apply_layout

TABLE6_LABELS = {
    "max_abs_deviation_deg": "max |e| (deg)",
    "mean_deviation_deg": "mean e (deg)",
    "std_deviation_deg": "std e (deg)",
}


def distributions_figure(runs: pd.DataFrame, std_limit_deg: float | None = 3.0) -> go.Figure:
    """Per Table 6 figure: a box over the runs, and every run as a point (pass green / fail red)."""
    fig = make_subplots(rows=1, cols=3, subplot_titles=tuple(TABLE6_LABELS.values()), horizontal_spacing=0.08)
    ok = runs[runs["status"] == "ok"] if not runs.empty else runs
    passed = ok["passed"].fillna(False).astype(bool).to_numpy() if not ok.empty else np.zeros(0, bool)
    names = ok["run_key"].astype(str).to_numpy() if not ok.empty else np.zeros(0, str)
    colours = np.where(passed, "#2ca02c", "#d62728").tolist()
    for k, col in enumerate(TABLE6_LABELS, start=1):
        v = pd.to_numeric(ok[col], errors="coerce").to_numpy(dtype=float) if not ok.empty else np.zeros(0)
        fig.add_trace(
            go.Box(
                x=["runs"] * v.size,
                y=v,
                boxpoints=False,
                line=dict(color="#7f7f7f"),
                fillcolor="rgba(0,0,0,0)",
                showlegend=False,
                hoverinfo="skip",
            ),
            row=1,
            col=k,
        )
        # a box takes one colour only: the runs are drawn over it, coloured by their verdict
        fig.add_trace(
            go.Scatter(
                x=["runs"] * v.size,
                y=v,
                mode="markers",
                text=names,
                showlegend=False,
                hovertemplate="%{text}: %{y:.3f}<extra></extra>",
                marker=dict(color=colours, size=9, line=dict(color="white", width=1)),
            ),
            row=1,
            col=k,
        )
    if std_limit_deg is not None:
        fig.add_hline(
            y=std_limit_deg, line_dash="dot", line_color="#d62728", annotation_text="pass limit", row=1, col=3
        )
    return apply_layout(fig, "Table 6 across runs (green: passed, red: failed)", height=360)
