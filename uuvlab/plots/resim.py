"""Figures and tables of the closed-loop what-if panel: recorded, baseline and what-if overlaid."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
import plotly.graph_objects as go

from .downsample import DEFAULT_POINTS, visible
from .layout import GREY, OKABE_ITO, apply_layout

if TYPE_CHECKING:
    from uuvlab.resim.result import ResimResult

#: One colour and dash per run, the same on every figure of the panel.
RUN_STYLE: dict[str, tuple[str, str, str]] = {
    "recorded": ("recorded", OKABE_ITO["blue"], "solid"),
    "baseline": ("baseline (recorded config, re-simulated)", GREY, "dot"),
    "whatif": ("what-if", OKABE_ITO["orange"], "solid"),
}

#: Signals the panel draws: (series name, column, y-axis title, figure title).
SIGNALS: dict[str, tuple[str, str, str, str]] = {
    "heading": ("heading", "heading_deg", "deg", "Heading (compass, unwrapped across north)"),
    "deviation": ("heading", "deviation_deg", "deg", "Heading deviation e_h"),
    "alpha3": ("alpha3", "alpha3_deg", "deg", "alpha3 (planned heading change)"),
    "lateral": ("lateral", "lateral_offset_m", "m", "Lateral offset (planner's estimate)"),
}

TABLE6_COLUMNS = {
    "max_abs_deviation_deg": "max |e| (deg)",
    "mean_deviation_deg": "mean e (deg)",
    "std_deviation_deg": "std e (deg)",
}


def table6_frame(result: ResimResult) -> pd.DataFrame:
    """The Table 6 rows: recorded, baseline, what-if (and the estimate and band rows when there are)."""
    rows: list[dict[str, Any]] = []
    for label, t6 in result.table6().items():
        rows.append(
            {"run": RUN_STYLE[label][0], **{v: t6[k] for k, v in TABLE6_COLUMNS.items()}, "passed": t6["passed"]}
        )
    exact = result.credibility.verdict == "EXACT"
    if not exact:
        est = result.estimate
        rows.append(
            {
                "run": "estimate (recorded + what-if - baseline)",
                **{v: est[k] for k, v in TABLE6_COLUMNS.items()},
                "passed": result.estimate_passed,  # its own verdict, not the what-if's
            }
        )
    band = result.band if exact else result.estimate_band
    if band:
        n = len(result.ensemble)
        rows.append({"run": f"band low (ensemble of {n})", **{v: band[k][0] for k, v in TABLE6_COLUMNS.items()}})
        rows.append({"run": f"band high (ensemble of {n})", **{v: band[k][1] for k, v in TABLE6_COLUMNS.items()}})
    return pd.DataFrame(rows, columns=["run", *TABLE6_COLUMNS.values(), "passed"])


def effect_frame(result: ResimResult) -> pd.DataFrame:
    """The what-if's effect (what-if - baseline) per Table 6 figure, its band, and whether the band
    excludes zero (``ResimResult.effect_band`` / ``distinguishable``)."""
    band, told = result.effect_band, result.distinguishable
    rows = [
        {
            "figure": label,
            "effect (deg)": result.effect[key],
            "band low": band[key][0],
            "band high": band[key][1],
            "distinguishable from zero": "yes" if told[key] else "no",
        }
        for key, label in TABLE6_COLUMNS.items()
    ]
    return pd.DataFrame(rows, columns=["figure", "effect (deg)", "band low", "band high", "distinguishable from zero"])


def model_frame(result: ResimResult) -> pd.DataFrame:
    """The identified yaw model, one row per parameter with its 95 % interval (empty without one)."""
    model = result.model
    rows = []
    if model is not None:
        for key, label in (
            ("yaw_inertia_kgm2", "M_psi (kg m^2)"),
            ("yaw_damping_linear", "N_r (N m s)"),
            ("yaw_damping_quadratic", "N_r|r| (N m s^2)"),
            ("disturbance_moment_nm", "disturbance (N m)"),
        ):
            e = getattr(model, key)
            rows.append({"parameter": label, "value": e.value, "ci95 low": e.ci95_lo, "ci95 high": e.ci95_hi})
    return pd.DataFrame(rows, columns=["parameter", "value", "ci95 low", "ci95 high"])


def overlay_figure(
    result: ResimResult, signal: str, t0: float | None = None, t1: float | None = None, max_points: int = DEFAULT_POINTS
) -> go.Figure:
    """One signal of the three runs overlaid (the deviation with the +-2 deg arrival band)."""
    series, column, unit, title = SIGNALS[signal]
    fig = go.Figure()
    if signal == "deviation":
        for level in (-2.0, 2.0):
            fig.add_hline(y=level, line=dict(color=GREY, width=1, dash="dash"))
    for label in ("recorded", "baseline", "whatif"):
        frame = result.run(label).series()[series]
        t = frame["t_s"].to_numpy(float)
        y = frame[column].to_numpy(float)
        if signal == "heading":  # across north: drawn continuous (350 -> 375 deg), not as a jump to 0
            y = np.rad2deg(np.unwrap(np.deg2rad(y)))
        idx = visible(t, y, t0, t1, max_points)
        name, colour, dash = RUN_STYLE[label]
        fig.add_trace(go.Scatter(x=t[idx], y=y[idx], mode="lines", name=name, line=dict(color=colour, dash=dash)))
    fig.update_xaxes(title_text="t (s)")
    fig.update_yaxes(title_text=unit)
    return apply_layout(fig, title)


def path_figure(result: ResimResult) -> go.Figure:
    """The paths in the tunnel (ground truth: station along the axis, lateral offset), walls at +-R."""
    fig = go.Figure()
    half = result.world.scenario.half_width_m
    for wall in (-half, half):
        fig.add_hline(y=wall, line=dict(color=GREY, width=2))
    fig.add_hline(y=0.0, line=dict(color=GREY, width=1, dash="dash"))
    for label in ("recorded", "baseline", "whatif"):
        gt = result.run(label).log.ground_truth
        if not len(gt):
            continue
        x = gt["station_m"].to_numpy(float)
        y = gt["lateral_offset_m"].to_numpy(float)
        idx = visible(np.arange(len(x), dtype=float), y, None, None, DEFAULT_POINTS)
        name, colour, dash = RUN_STYLE[label]
        fig.add_trace(go.Scatter(x=x[idx], y=y[idx], mode="lines", name=name, line=dict(color=colour, dash=dash)))
    fig.update_xaxes(title_text="station along the axis (m)")
    fig.update_yaxes(title_text="lateral offset (m, + right)")
    return apply_layout(fig, "Path in the tunnel (ground truth)")
