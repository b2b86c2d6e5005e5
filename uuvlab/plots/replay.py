"""Figures and tables of the Replay page: recorded vs re-run per signal, residuals, configs."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from uuvlab.logs.angles import wrap180_array
from uuvlab.replay.comparison import HEADINGS, SIGNALS

from .downsample import DEFAULT_POINTS, visible
from .layout import MEASURED, RERUN, RESIDUAL, apply_layout, mark_x
from .mission import xy_trace

#: Points per trace of the overlays: three traces per signal, four signals by default, so half the
#: usual budget keeps the page's SVG near the Mission page's (the residual picks the samples kept:
#: a divergence survives)
OVERLAY_POINTS = DEFAULT_POINTS // 2
#: ``table.signal`` names that can be drawn (numbers and flags; the plan status is text).
PLOTTABLE = tuple(f"{t}.{s}" for t, names in SIGNALS.items() for s in names if s != "status")
#: Drawn by default (with the signal that diverged first): the planner's output and the controller's.
#: Two, not four: every signal is three traces, and the page's SVG is what the user waits for.
DEFAULT_SIGNALS = ("plan.alpha3_deg", "control.yaw_moment_nm")


def residual(table: str, signal: str, recorded: np.ndarray, rerun: np.ndarray) -> np.ndarray:
    """re-run - recorded, wrapped to (-180, 180] for compass angles."""
    d = np.asarray(rerun, dtype=float) - np.asarray(recorded, dtype=float)
    return wrap180_array(d) if signal in HEADINGS else d


def overlay_figure(
    aligned: pd.DataFrame,
    name: str,
    first_divergence_t_s: float | None = None,
    t0: float | None = None,
    t1: float | None = None,
    max_points: int = DEFAULT_POINTS,
) -> go.Figure:
    """Recorded and re-run values of one signal overlaid (top) and their residual (bottom)."""
    return overlays_figure({name: aligned}, first_divergence_t_s, t0, t1, max_points)


def overlays_figure(
    aligned: Mapping[str, pd.DataFrame],
    first_divergence_t_s: float | None = None,
    t0: float | None = None,
    t1: float | None = None,
    max_points: int = OVERLAY_POINTS,
) -> go.Figure:
    """Per signal (``table.signal`` -> ``ReplayResult.aligned[table]``): recorded and re-run overlaid, then
    their residual; all on one shared time axis, the replay's first divergence marked across."""
    names = list(aligned)
    n = max(len(names), 1)
    titles = [t for name in names for t in (f"{name}: recorded and re-run", f"{name}: re-run - recorded")]
    fig = make_subplots(
        rows=2 * n,
        cols=1,
        shared_xaxes=True,
        vertical_spacing=0.18 / (2 * n),
        row_heights=[0.65, 0.35] * n,
        subplot_titles=titles or None,
    )
    for k, name in enumerate(names):
        table, signal = name.split(".", 1)
        frame = aligned[name]
        if not frame.empty:
            _add_overlay(fig, frame, table, signal, t0, t1, max_points, first=k == 0, row=2 * k + 1)
        fig.update_yaxes(title_text=axis_title(signal), row=2 * k + 1, col=1)
        unit = axis_title(signal).rpartition("(")[2].rstrip(")") if "(" in axis_title(signal) else "value"
        fig.update_yaxes(title_text=f"residual ({unit})", row=2 * k + 2, col=1)
    if first_divergence_t_s is not None:
        x = float(first_divergence_t_s)
        mark_x(fig, x, RESIDUAL)
    title = "Recorded vs re-run" + (
        f", first divergence at {first_divergence_t_s:.2f} s (dashed)" if first_divergence_t_s is not None else ""
    )
    apply_layout(fig, title, height=110 + 300 * n)
    fig.update_annotations(x=0, xanchor="left", font_size=13)
    fig.update_xaxes(title_text="time (s)", row=2 * n, col=1)
    if t0 is not None and t1 is not None:
        fig.update_xaxes(range=[t0, t1])
    return fig


#: units of the signals' name endings
_UNITS = {"_deg": "deg", "_nm": "N·m", "_n": "N", "_m": "m", "_s": "s"}


def axis_title(signal: str) -> str:
    """A signal's axis title with its unit, from its name (``yaw_moment_nm`` -> ``yaw moment (N·m)``)."""
    for end, unit in _UNITS.items():
        if signal.endswith(end):
            return f"{signal[: -len(end)].replace('_', ' ')} ({unit})"
    return f"{signal.replace('_', ' ')} (flag)" if signal.startswith(("saturated", "yaw_saturated")) else signal


def _add_overlay(
    fig: go.Figure,
    aligned: pd.DataFrame,
    table: str,
    signal: str,
    t0: float | None,
    t1: float | None,
    max_points: int,
    *,
    first: bool = True,
    row: int = 1,
) -> None:
    """The recorded and re-run lines (``row``) and the residual (``row + 1``) of the samples on both sides."""
    both = aligned[aligned["_side"] == "both"]
    t = both["t_s"].to_numpy(dtype=float)
    rec = both[f"{signal}_recorded"].to_numpy(dtype=float)
    new = both[f"{signal}_rerun"].to_numpy(dtype=float)
    res = residual(table, signal, rec, new)
    if signal in HEADINGS and rec.size:
        # drawn around the first recorded value, so a run near north does not jump 0 <-> 360
        ref = float(rec[np.isfinite(rec)][0]) if np.isfinite(rec).any() else 0.0
        rec, new = ref + wrap180_array(rec - ref), ref + wrap180_array(new - ref)
    # the residual picks the samples: a divergence must survive downsampling
    idx = visible(t, res, t0, t1, max_points)
    x = t[idx].astype(np.float32)
    lines = (
        (rec, "recorded", dict(color=MEASURED), 0),
        (new, "re-run", dict(color=RERUN, dash="dash"), 0),
        (res, "re-run - recorded", dict(color=RESIDUAL), 1),
    )
    for y, label, line, dr in lines:
        tr = xy_trace(x, y[idx].astype(np.float32), label, mode="lines", line=line, legendgroup=label, showlegend=first)
        fig.add_trace(tr, row=row + dr, col=1)


def _flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def config_table(recorded: Mapping[str, Any] | None, used: Mapping[str, Any]) -> pd.DataFrame:
    """Recorded and used controller configs side by side: ``key, recorded, used, changed``."""
    rec = _flatten(recorded) if recorded is not None else {}
    new = _flatten(used)
    rows: list[dict[str, Any]] = []
    for key in list(dict.fromkeys(list(rec) + list(new))):
        a, b = rec.get(key), new.get(key)
        rows.append(
            {
                "key": key,
                "recorded": "-" if recorded is None else str(a),
                "used": str(b),
                "changed": recorded is not None and a != b,
            }
        )
    return pd.DataFrame(rows, columns=["key", "recorded", "used", "changed"])
