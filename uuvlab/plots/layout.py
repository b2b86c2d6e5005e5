"""The look every dashboard figure shares: one layout and one palette, so the pages read as one app.

Colours are the Okabe-Ito palette (Okabe & Ito 2008, "Color Universal Design"),
chosen to stay apart for the common colour-vision deficiencies (protan, deutan,
tritan); one grey for reference lines. A PASS / FAIL is never told by colour
alone: ``VERDICT_MARKS`` pairs each colour with a symbol and the text says it.
"""

from __future__ import annotations

from typing import Any

import plotly.graph_objects as go
import plotly.io as pio

#: The Okabe-Ito palette by name.
OKABE_ITO: dict[str, str] = {
    "black": "#000000",
    "orange": "#E69F00",
    "sky_blue": "#56B4E9",
    "bluish_green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "reddish_purple": "#CC79A7",
}
#: Reference lines, boxes and other marks that carry no series (not a data colour).
GREY = "#7F7F7F"
#: Every colour a figure may use.
PALETTE: frozenset[str] = frozenset(OKABE_ITO.values()) | {GREY}

#: What each colour means, one role per idea.
MEASURED = OKABE_ITO["blue"]
TARGET = OKABE_ITO["bluish_green"]
RERUN = OKABE_ITO["orange"]
RESIDUAL = OKABE_ITO["vermillion"]
ALPHA3 = OKABE_ITO["reddish_purple"]
BAND = OKABE_ITO["bluish_green"]
MARK = OKABE_ITO["vermillion"]
#: PASS / FAIL as colour and symbol together.
VERDICT_MARKS: dict[bool, tuple[str, str]] = {
    True: (OKABE_ITO["bluish_green"], "circle"),
    False: (OKABE_ITO["vermillion"], "x"),
}

#: The white template, as plotly's default: set on a figure it is deep-copied each time (~0.1 s a
#: figure); as the default, a new figure takes it once, cheaply.
TEMPLATE = "plotly_white"
pio.templates.default = TEMPLATE

#: Height, margins, the title top left, the legend at the figure's foot (however many lines it
#: wraps to on a narrow screen, it pushes the plot up, never into the title), the toolbar upright
#: on the right (so a title never runs into it), the palette
#: as colorway, and ``uirevision`` kept so a rerun keeps the user's zoom and hidden traces.
BASE_LAYOUT: dict[str, Any] = dict(
    height=320,
    margin=dict(l=60, r=40, t=80, b=40),
    legend=dict(orientation="h", yref="container", y=0, yanchor="bottom", x=0, xanchor="left"),
    title=dict(x=0, xref="paper", xanchor="left", y=0.98, yanchor="top", font=dict(size=15)),
    modebar=dict(orientation="v"),
    colorway=list(OKABE_ITO.values()),
    uirevision="keep",
)


def axis_ref(row: int, axis: str = "y") -> str:
    """The name of a one-column subplot's axis: ``y`` for row 1, ``y2`` for row 2..."""
    return axis if row == 1 else f"{axis}{row}"


def mark_x(fig: go.Figure, x: float, colour: str = GREY, dash: str = "dash") -> go.Figure:
    """A vertical line at ``x`` across the whole figure (every row of a shared x axis) in one shape.

    One shape on the figure's height is much cheaper to build than ``add_vline`` on every subplot.
    """
    fig.add_shape(type="line", xref="x", x0=x, x1=x, yref="paper", y0=0, y1=1, line=dict(color=colour, dash=dash))
    return fig


def band_y(fig: go.Figure, y0: float, y1: float, row: int = 1, colour: str = BAND) -> go.Figure:
    """A shaded horizontal band ``y0..y1`` across the full width of the subplot in ``row``."""
    fig.add_shape(
        type="rect",
        xref=axis_ref(row, "x") + " domain",
        x0=0,
        x1=1,
        yref=axis_ref(row),
        y0=y0,
        y1=y1,
        fillcolor=colour,
        opacity=0.12,
        line_width=0,
        layer="below",
    )
    return fig


def apply_layout(fig: go.Figure, title: str, *, height: int | None = None) -> go.Figure:
    """``BASE_LAYOUT`` (with another ``height``, when given) and ``title`` on ``fig``."""
    fig.update_layout(**(BASE_LAYOUT if height is None else {**BASE_LAYOUT, "height": height}))
    fig.update_layout(title_text=title)
    return fig
