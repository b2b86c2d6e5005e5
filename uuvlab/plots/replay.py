"""Figures and tables of the Replay page: recorded vs re-run per signal, residuals, configs."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from uuvlab.metrics.deviation import wrap180_array
from uuvlab.replay.comparison import HEADINGS, SIGNALS

from .downsample import DEFAULT_POINTS, visible
from .layout import apply_layout

#: ``table.signal`` names that can be drawn (numbers and flags; the plan status is text).
PLOTTABLE = tuple(f"{t}.{s}" for t, names in SIGNALS.items() for s in names if s != "status")
DEFAULT_SIGNALS = ("plan.alpha3_deg", "plan.desired_heading_deg", "control.yaw_moment_nm", "thrusters.t1_n")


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
    """Recorded and re-run values of one signal overlaid (top) and their residual (bottom).

    ``aligned`` is ``ReplayResult.aligned[table]``; the first divergence of the
    whole replay is marked on both rows.
    """
    table, signal = name.split(".", 1)
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.07, row_heights=[0.65, 0.35])
    if not aligned.empty:
        _add_overlay(fig, aligned, table, signal, t0, t1, max_points)
    if first_divergence_t_s is not None:
        x = float(first_divergence_t_s)
        fig.add_vline(
            x=x,
            line_dash="dash",
            line_color="#d62728",
            row=1,
            col=1,
            annotation_text=f"first divergence {x:.2f} s",
            annotation_position="top right",
        )
        fig.add_vline(x=x, line_dash="dash", line_color="#d62728", row=2, col=1)
    apply_layout(fig, name, height=380)
    fig.update_yaxes(title_text=signal, row=1, col=1)
    fig.update_yaxes(title_text="residual", row=2, col=1)
    fig.update_xaxes(title_text="time (s)", row=2, col=1)
    if t0 is not None and t1 is not None:
        fig.update_xaxes(range=[t0, t1])
    return fig


def _add_overlay(
    fig: go.Figure,
    aligned: pd.DataFrame,
    table: str,
    signal: str,
    t0: float | None,
    t1: float | None,
    max_points: int,
) -> None:
    """The recorded and re-run lines (row 1) and the residual (row 2) of the samples on both sides."""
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
        (rec, "recorded", dict(color="#1f77b4"), 1),
        (new, "re-run", dict(color="#ff7f0e", dash="dash"), 1),
        (res, "re-run - recorded", dict(color="#d62728"), 2),
    )
    for y, label, line, row in lines:
        fig.add_trace(
            go.Scattergl(x=x, y=y[idx].astype(np.float32), name=label, mode="lines", line=line), row=row, col=1
        )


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
