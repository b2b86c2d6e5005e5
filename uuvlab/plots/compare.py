"""The Compare view's figure: several runs overlaid on one aligned axis.

``compare_figure(runs, alignment)`` stacks four panels on a shared x (the
alignment's axis, ``uuvlab.metrics.align``): heading deviation e_h, the
planner's alpha3, the lateral offset (ground truth where the run has it, else
the sonar estimate of the plans) and the thrust (the largest |T_i| of each
command, or one thruster). Each run is one colour and one legend group: a
click on its name hides it in every panel. Traces are cut to the visible x
range and downsampled the way the Mission page does it
(``downsample.visible``, min-max), under a point budget for the whole figure
so ten one-hour runs stay small; each run's events can be drawn too
(``plots.events``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from uuvlab.logs.units import NEWTONS, thrust_label, thrust_short
from uuvlab.metrics.align import Alignment, RunAxis
from uuvlab.metrics.events import EventSet
from uuvlab.metrics.format import fmt_setting

from .downsample import DEFAULT_POINTS, visible
from .events import event_shapes, put_shapes
from .layout import BAND, OKABE_ITO, apply_layout

#: One colour per run, Okabe-Ito (told apart with any colour vision); past eight runs the colours repeat
#: with a dashed line (``run_style``).
RUN_COLOURS = tuple(
    OKABE_ITO[c]
    for c in ("blue", "orange", "bluish_green", "reddish_purple", "vermillion", "sky_blue", "black", "yellow")
)
#: Points for the whole figure: ten runs x four panels stay well under 2 MB of JSON.
FIGURE_POINTS = 48_000
#: The least a trace is given, however many runs are overlaid.
MIN_POINTS = 400
PANELS = ("heading deviation e_h (deg)", "alpha3 (deg)", "lateral offset (m, + right)", "thrust (N)")
THRUST_CHOICES = ("max |T|", "T1", "T2", "T3", "T4")


@dataclass(frozen=True, eq=False)
class CompareRun:
    """One run to overlay: its name, axis, and the series drawn (MissionLog tables / a RunScore's deviation)."""

    name: str
    axis: RunAxis
    deviation: pd.DataFrame
    plan: pd.DataFrame
    ground_truth: pd.DataFrame
    thrusters: pd.DataFrame
    events: EventSet | None = None
    #: the unit of ``thrusters`` (``MissionLog.thrust_unit``): the thrust panel says it
    thrust_unit: str = NEWTONS


def thrust_axis(runs: Sequence[CompareRun]) -> str:
    """The thrust panel's axis title: the runs' one unit, or the units named when runs differ (nothing is converted)."""
    units = list(dict.fromkeys(r.thrust_unit for r in runs)) or [NEWTONS]
    if len(units) == 1:
        return thrust_label(units[0])
    return f"thrust, mixed units ({', '.join(thrust_short(u) for u in units)})"


def points_per_trace(n_traces: int, max_points: int = DEFAULT_POINTS) -> int:
    """The budget of one trace when ``n_traces`` share the figure's ``FIGURE_POINTS``."""
    if n_traces <= 0:
        return max_points
    return max(MIN_POINTS, min(max_points, FIGURE_POINTS // n_traces))


def thrust_series(thrusters: pd.DataFrame, choice: str) -> pd.DataFrame:
    """``t_s`` and ``thrust_n``: the largest |T_i| of each command (``max |T|``) or one thruster's thrust."""
    if choice not in THRUST_CHOICES:
        raise ValueError(f"unknown thrust choice {choice!r} (one of {', '.join(THRUST_CHOICES)})")
    if thrusters.empty:
        return pd.DataFrame({"t_s": [], "thrust_n": []})
    if choice == "max |T|":
        value = thrusters[[f"t{k}_n" for k in range(1, 5)]].abs().max(axis=1)
    else:
        value = thrusters[f"t{choice[1]}_n"]
    return pd.DataFrame({"t_s": thrusters["t_s"].to_numpy(dtype=float), "thrust_n": value.to_numpy(dtype=float)})


def _lateral(run: CompareRun) -> tuple[pd.DataFrame, str]:
    """The lateral offset to draw: ground truth when the run has it, else the plans' sonar estimate."""
    if not run.ground_truth.empty:
        return run.ground_truth, "ground truth"
    plan = run.plan
    good = plan[plan["status"].isin(("OK", "ONE_SIDE"))] if not plan.empty else plan
    return good, "sonar estimate"


def aligned_trace(
    df: pd.DataFrame,
    col: str,
    axis: RunAxis,
    x_range: tuple[float, float] | None,
    max_points: int,
    **kw: object,
) -> go.Scatter:
    """One line of ``df[col]`` on the aligned x: cut to ``x_range``, downsampled (min-max) under ``max_points``."""
    if df.empty:
        return go.Scatter(x=[], y=[], mode="lines", **kw)
    x = axis.x(df["t_s"].to_numpy(dtype=float))
    y = df[col].to_numpy(dtype=float)
    keep = np.isfinite(x)
    x, y = x[keep], y[keep]
    lo, hi = (None, None) if x_range is None else x_range
    idx = visible(x, y, lo, hi, max_points, "minmax")
    return go.Scatter(x=x[idx].astype(np.float32), y=y[idx].astype(np.float32), mode="lines", **kw)


def run_style(i: int) -> dict[str, Any]:
    """The line of the ``i``-th run: its colour, solid for the first eight runs, then dashed."""
    return dict(color=RUN_COLOURS[i % len(RUN_COLOURS)], width=1.4, dash="solid" if i < len(RUN_COLOURS) else "dash")


def _run_traces(
    run: CompareRun, line: dict[str, Any], x_range: tuple[float, float] | None, n: int, thrust: str
) -> list[go.Scatter]:
    """The four traces of one run (panel order), one legend entry for all of them."""
    lateral, source = _lateral(run)
    series = (
        (run.deviation, "deviation_deg", ""),
        (run.plan, "alpha3_deg", ""),
        (lateral, "lateral_offset_m", f" ({source})"),
        (thrust_series(run.thrusters, thrust), "thrust_n", f" ({thrust})"),
    )
    out = []
    for row, (df, col, note) in enumerate(series):
        out.append(
            aligned_trace(
                df,
                col,
                run.axis,
                x_range,
                n,
                name=run.name,
                legendgroup=f"run-{run.name}",
                showlegend=row == 0,
                line=line,
                hovertemplate=f"{run.name}{note}<br>x %{{x:.2f}}<br>%{{y:.3f}}<extra></extra>",
            )
        )
    return out


def x_extent(runs: Sequence[CompareRun]) -> tuple[float, float] | None:
    """The smallest and largest aligned x of the aligned runs' deviation samples (None: nothing to draw)."""
    lo, hi = np.inf, -np.inf
    for run in runs:
        if run.axis.ok and not run.deviation.empty:
            x = run.axis.x(run.deviation["t_s"].to_numpy(dtype=float))
            x = x[np.isfinite(x)]
            if x.size:
                lo, hi = min(lo, float(x.min())), max(hi, float(x.max()))
    return (lo, hi) if lo <= hi else None


def compare_figure(
    runs: Sequence[CompareRun],
    alignment: Alignment,
    *,
    x_range: tuple[float, float] | None = None,
    thrust: str = "max |T|",
    event_kinds: Sequence[str] = (),
    max_points: int = DEFAULT_POINTS,
    band_deg: float = 2.0,
) -> go.Figure:
    """The four panels of every aligned run (see the module docstring); unaligned runs are left out.

    ``event_kinds``: which kinds of each run's events to draw (none by default).
    """
    shown = [r for r in runs if r.axis.ok]
    n = points_per_trace(4 * len(shown), max_points)
    thrust_title = thrust_axis(shown)
    titles = (*PANELS[:3], thrust_title)
    fig = make_subplots(rows=4, cols=1, shared_xaxes=True, vertical_spacing=0.05, subplot_titles=titles)
    traces = [tr for i, run in enumerate(shown) for tr in _run_traces(run, run_style(i), x_range, n, thrust)]
    if traces:  # in one call: add_trace one by one re-validates the figure each time
        fig.add_traces(traces, rows=[1 + k % 4 for k in range(len(traces))], cols=[1] * len(traces))
    fig.add_hrect(y0=-band_deg, y1=band_deg, fillcolor=BAND, opacity=0.10, line_width=0, row=1, col=1)
    if event_kinds:
        shapes = [
            shape
            for run in shown
            if run.events is not None
            for shape in event_shapes(run.events, kinds=event_kinds, x_of=run.axis.x)
        ]
        put_shapes(fig, one_legend_entry_per_kind(shapes))
    apply_layout(fig, f"{len(shown)} runs, {alignment.describe()}", height=1000)
    for row, title in enumerate(("e_h (deg)", "alpha3 (deg)", "offset (m)", thrust_title), start=1):
        fig.update_yaxes(title_text=title, row=row, col=1)
    fig.update_xaxes(title_text=alignment.x_title, row=4, col=1)
    if x_range is not None:
        fig.update_xaxes(range=list(x_range))
    return fig


def one_legend_entry_per_kind(shapes: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Several runs' events of one kind share a group: only the first shape of a group keeps a legend entry,
    named without the count (which was one run's)."""
    seen: set[str] = set()
    for shape in shapes:
        group = shape["legendgroup"]
        shape["showlegend"] = group not in seen
        if group not in seen:
            shape["name"] = shape["name"].rsplit(" (", 1)[0]
        seen.add(group)
    return shapes


def settings_diff(settings: Mapping[str, Mapping[str, Any]]) -> pd.DataFrame:
    """The settings that differ between runs: one row per setting (e.g. ``pid.kp``), one column per run.

    ``settings``: run name -> its settings as ``uuvlab.logs.settings.log_settings`` reads them (a uuvlab
    log's recorded controller config flattened, an ArduPilot log's parameters; empty when it records
    none). Each run is compared with the first by ``diff_settings`` (numbers by value); a setting a run
    lacks shows as ``(not set)``. Empty when every run has the same settings.
    """
    from uuvlab.logs.settings import diff_settings

    runs = list(settings)
    if not runs:
        return pd.DataFrame(columns=["setting"])
    first = settings[runs[0]]
    names = sorted({d.name for r in runs[1:] for d in diff_settings(first, settings[r]).differences})
    rows = [{"setting": n, **{r: fmt_setting(settings[r].get(n)) for r in runs}} for n in names]
    return pd.DataFrame(rows, columns=["setting", *runs])
