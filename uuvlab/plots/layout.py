"""The look every dashboard figure shares: one layout, so the pages read as one app."""

from __future__ import annotations

from typing import Any

import plotly.graph_objects as go

#: Height, margins, a legend above the plot, the title inside the top margin, a white
#: template, and ``uirevision`` kept so a rerun keeps the user's zoom and hidden traces.
BASE_LAYOUT: dict[str, Any] = dict(
    height=320,
    margin=dict(l=60, r=20, t=70, b=40),
    legend=dict(orientation="h", y=1.02, yanchor="bottom", x=1, xanchor="right"),
    title=dict(y=0.97, yanchor="top"),
    template="plotly_white",
    uirevision="keep",
)


def apply_layout(fig: go.Figure, title: str, *, height: int | None = None) -> go.Figure:
    """``BASE_LAYOUT`` (with another ``height``, when given) and ``title`` on ``fig``."""
    fig.update_layout(**(BASE_LAYOUT if height is None else {**BASE_LAYOUT, "height": height}))
    fig.update_layout(title_text=title)
    return fig
