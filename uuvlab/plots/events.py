"""Mission events on any time figure: marker lines for instants, shaded spans for stretches.

``add_events(fig, events)`` draws the events of ``uuvlab.metrics.events``
(an ``EventSet`` or a sequence of ``Event``) as Plotly shapes across the
whole figure height (every subplot of a shared time axis). Each kind is one
legend group with one legend entry ("target change (3)"), so a click on the
legend shows or hides every event of that kind; ``hidden`` kinds start as
legend-only. ``x_of`` maps log times to the figure's x (an aligned axis of
the Compare view); by default x is the log time.
"""

from __future__ import annotations

import functools
import importlib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import plotly.graph_objects as go

from uuvlab.metrics.events import KINDS, Event, EventSet

from .layout import GREY, OKABE_ITO


@dataclass(frozen=True)
class EventStyle:
    """How one kind of event is drawn: its legend name, colour, and line dash or span opacity."""

    legend: str
    colour: str
    dash: str = "dash"
    opacity: float = 0.15


#: The style of every kind (the shared Okabe-Ito palette: told apart with any colour vision).
STYLES: dict[str, EventStyle] = {
    "target": EventStyle("target change", OKABE_ITO["bluish_green"], "dash"),
    "status": EventStyle("planner ONE_SIDE / NO_WALLS", OKABE_ITO["orange"], opacity=0.18),
    "saturation": EventStyle("saturated command", OKABE_ITO["vermillion"], opacity=0.18),
    "gap": EventStyle("gap (no data)", GREY, opacity=0.25),
    "mode": EventStyle("mode change", OKABE_ITO["reddish_purple"], "dot"),
    "excluded": EventStyle("not scored (no heading controller)", OKABE_ITO["reddish_purple"], opacity=0.12),
    "window": EventStyle("evaluation window", OKABE_ITO["sky_blue"], opacity=0.08),
    "divergence": EventStyle("first divergence", OKABE_ITO["black"], "solid"),
}
#: Kinds shown from the start; the rest begin hidden (one click on the legend shows them).
SHOWN_KINDS = ("target", "status", "gap", "mode", "excluded", "window", "divergence")
#: At most this many shapes per kind: a long log's saturation flicker must not cost the page.
MAX_PER_KIND = 300


def _events(events: EventSet | Iterable[Event]) -> tuple[Event, ...]:
    return events.events if isinstance(events, EventSet) else tuple(events)


def _merge_spans(spans: Sequence[tuple[float, float]], max_count: int) -> list[tuple[float, float]]:
    """Spans in order; when there are more than ``max_count``, neighbours closest together are joined."""
    out = sorted(spans)
    if len(out) <= max_count:
        return out
    gaps = np.array([b[0] - a[1] for a, b in zip(out[:-1], out[1:])])
    # keep the max_count - 1 widest separations; every other neighbour pair becomes one span
    cut = set(np.argsort(-gaps, kind="stable")[: max_count - 1].tolist())
    merged = [out[0]]
    for i, span in enumerate(out[1:]):
        if i in cut:
            merged.append(span)
        else:
            merged[-1] = (merged[-1][0], max(merged[-1][1], span[1]))
    return merged


def _positions(
    found: Sequence[Event], x_of: Callable[[np.ndarray], np.ndarray] | None
) -> list[tuple[float, float | None]]:
    """(x0, x1) per event (x1 None for an instant) in the figure's x, dropping what maps to no x."""
    start = np.array([e.start_s for e in found], dtype=float)
    end = np.array([e.end_s if e.end_s is not None else np.nan for e in found], dtype=float)
    if x_of is not None:
        start, end = x_of(start), x_of(end)
    out: list[tuple[float, float | None]] = []
    for e, a, b in zip(found, start.tolist(), end.tolist()):
        if not np.isfinite(a):
            continue
        out.append((a, b if e.is_span and np.isfinite(b) else None))
    return out


def _shapes(kind: str, found: Sequence[Event], x_of: Callable[[np.ndarray], np.ndarray] | None) -> list[dict[str, Any]]:
    """The shapes of one kind, without their legend fields."""
    st = STYLES[kind]
    pos = _positions(found, x_of)
    spans = _merge_spans([(a, b) for a, b in pos if b is not None], MAX_PER_KIND)
    instants = sorted(a for a, b in pos if b is None)[:MAX_PER_KIND]
    common = dict(xref="x", yref="paper", y0=0, y1=1, layer="below")
    out = [
        dict(type="rect", x0=a, x1=max(b, a), fillcolor=st.colour, opacity=st.opacity, line_width=0, **common)
        for a, b in spans
    ]
    out += [
        dict(type="line", x0=a, x1=a, line=dict(color=st.colour, dash=st.dash, width=1.5), **common) for a in instants
    ]
    return out


def event_shapes(
    events: EventSet | Iterable[Event],
    *,
    kinds: Sequence[str] | None = None,
    hidden: Sequence[str] | None = None,
    x_of: Callable[[np.ndarray], np.ndarray] | None = None,
) -> list[dict[str, Any]]:
    """The shapes (plain dicts) that draw ``events``, legend fields set (see ``add_events``)."""
    found = _events(events)
    hidden_kinds = set(KINDS) - set(SHOWN_KINDS) if hidden is None else set(hidden)
    out: list[dict[str, Any]] = []
    for kind in KINDS:
        if kinds is not None and kind not in kinds:
            continue
        of_kind = [e for e in found if e.kind == kind]
        shapes = _shapes(kind, of_kind, x_of) if of_kind else []
        for i, shape in enumerate(shapes):
            shape.update(
                name=f"{STYLES[kind].legend} ({len(of_kind)})",
                legendgroup=f"event-{kind}",
                showlegend=i == 0,
                visible="legendonly" if kind in hidden_kinds else True,
            )
            out.append(shape)
    return out


def put_shapes(fig: go.Figure, shapes: Sequence[dict[str, Any]]) -> go.Figure:
    """Append ``shapes`` to the figure's in one assignment (``add_shape`` one by one re-validates every shape
    already there: 50 events took a second)."""
    if shapes:
        fig.layout.shapes = (*fig.layout.shapes, *shapes)
    return fig


def add_events(
    fig: go.Figure,
    events: EventSet | Iterable[Event],
    *,
    kinds: Sequence[str] | None = None,
    hidden: Sequence[str] | None = None,
    x_of: Callable[[np.ndarray], np.ndarray] | None = None,
) -> go.Figure:
    """Draw ``events`` on ``fig`` (see the module docstring); returns ``fig``.

    ``kinds``: which kinds to draw (default: every kind present); ``hidden``:
    the kinds that start legend-only (default: those not in ``SHOWN_KINDS``).
    """
    return put_shapes(fig, event_shapes(events, kinds=kinds, hidden=hidden, x_of=x_of))


def is_time_figure(fig: go.Figure) -> bool:
    """True when one of the figure's x axes is a time axis (its title starts with "time"): events belong there."""
    for name in fig.layout:
        if name.startswith("xaxis"):
            title = fig.layout[name].title.text
            if isinstance(title, str) and title.startswith("time"):
                return True
    return False


class FiguresWithEvents:
    """A figure module seen through ``with_events``: every ``*_figure`` builder adds the events to the time
    figures it returns (figures over another x, e.g. the path along the tunnel, are left as they are);
    every other name is the module's own."""

    def __init__(
        self, module: Any, events: EventSet | Iterable[Event], kinds: Sequence[str] | None, hidden: Sequence[str] | None
    ) -> None:
        self._module = module
        self._events = _events(events)
        self._kinds = kinds
        self._hidden = hidden

    def __getattr__(self, name: str) -> Any:
        attr = getattr(self._module, name)
        if not (name.endswith("_figure") and callable(attr)):
            return attr

        @functools.wraps(attr)
        def build(*args: Any, **kwargs: Any) -> Any:
            fig = attr(*args, **kwargs)
            if isinstance(fig, go.Figure) and is_time_figure(fig):
                add_events(fig, self._events, kinds=self._kinds, hidden=self._hidden)
            return fig

        return build


def with_events(
    module: Any,
    events: EventSet | Iterable[Event],
    *,
    kinds: Sequence[str] | None = None,
    hidden: Sequence[str] | None = None,
) -> Any:
    """``module`` (e.g. ``uuvlab.plots.mission``, or its dotted name) whose figure builders draw ``events``
    on every time figure.

    The one call a page makes to put the events on all its plots, e.g. inside the function that draws
    them: ``figs = with_events("uuvlab.plots.mission", events)`` (by name: a local ``figs`` cannot be
    built from the global ``figs`` it shadows).
    """
    if isinstance(module, str):
        module = importlib.import_module(module)
    return FiguresWithEvents(module, events, kinds, hidden)
