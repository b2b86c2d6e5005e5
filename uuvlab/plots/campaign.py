"""Figures of the Campaign page: distributions of the Table 6 figures across runs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from .layout import GREY, MARK, VERDICT_MARKS, apply_layout

TABLE6_LABELS = {
    "max_abs_deviation_deg": "max |e| (deg)",
    "mean_deviation_deg": "mean e (deg)",
    "std_deviation_deg": "std e (deg)",
}


def distributions_figure(runs: pd.DataFrame, std_limit_deg: float | None = 3.0) -> go.Figure:
    """Per Table 6 figure: a box over the runs, and every run as a point (PASS: green circle, FAIL: red x)."""
    fig = make_subplots(rows=1, cols=3, subplot_titles=tuple(TABLE6_LABELS.values()), horizontal_spacing=0.08)
    ok = runs[runs["status"] == "ok"] if not runs.empty else runs
    passed = ok["passed"].fillna(False).astype(bool).to_numpy() if not ok.empty else np.zeros(0, bool)
    names = ok["run_key"].astype(str).to_numpy() if not ok.empty else np.zeros(0, str)
    colours = [VERDICT_MARKS[bool(p)][0] for p in passed]
    symbols = [VERDICT_MARKS[bool(p)][1] for p in passed]
    verdicts = np.where(passed, "PASS", "FAIL")
    for k, col in enumerate(TABLE6_LABELS, start=1):
        v = pd.to_numeric(ok[col], errors="coerce").to_numpy(dtype=float) if not ok.empty else np.zeros(0)
        fig.add_trace(
            go.Box(
                x=["runs"] * v.size,
                y=v,
                boxpoints=False,
                line=dict(color=GREY),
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
                text=[f"{n} ({v})" for n, v in zip(names, verdicts)],
                showlegend=False,
                hovertemplate="%{text}: %{y:.3f}<extra></extra>",
                marker=dict(color=colours, symbol=symbols, size=9, line=dict(color="white", width=1)),
            ),
            row=1,
            col=k,
        )
    if std_limit_deg is not None:
        fig.add_hline(y=std_limit_deg, line_dash="dot", line_color=MARK, annotation_text="pass limit", row=1, col=3)
    apply_layout(fig, "Table 6 across runs (each point a run: PASS = green circle, FAIL = red x)", height=380)
    for k, label in enumerate(TABLE6_LABELS.values(), start=1):
        fig.update_yaxes(title_text=label, row=1, col=k)
    fig.update_xaxes(title_text="scored runs")
    fig.update_annotations(font_size=13)
    return fig
