"""The figure groups of a score as pure functions of arrays and tables (what each one
means is in ``score``'s module docstring): settling, overshoot, IAE, lateral offset,
alpha3, thruster saturation, sonar validity."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from uuvlab.onboard import PROBES, PlanStatus

#: Plan statuses whose alpha3 and lateral offset mean something (walls seen).
GOOD_PLAN = (PlanStatus.OK, PlanStatus.ONE_SIDE)


def settle_time(t_s: np.ndarray, values: np.ndarray, band: float, strict: bool = False) -> float | None:
    """``t_s`` of the first sample from which |value| stays within ``band`` to the end.

    ``strict`` uses ``< band`` instead of ``<= band``. None when the last sample
    is outside (or there is no sample).
    """
    if values.size == 0:
        return None
    inside = np.abs(values) < band if strict else np.abs(values) <= band
    if not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    first = 0 if outside.size == 0 else int(outside[-1]) + 1
    return float(t_s[first])


def overshoot(deviation: np.ndarray, segments: np.ndarray, band_deg: float) -> float:
    """Largest excursion past the target, opposite to the initial error (see ``score``)."""
    worst = 0.0
    for seg in np.unique(segments):
        e = deviation[segments == seg]
        out = np.flatnonzero(np.abs(e) > band_deg)
        if out.size == 0:
            continue
        sign = math.copysign(1.0, e[out[0]])
        worst = max(worst, float(np.max(-sign * e[out[0] :])))
    return worst


def iae(t_s: np.ndarray, deviation: np.ndarray, is_gap: np.ndarray) -> float:
    """Integral of |e| dt (deg s), trapezoidal, skipping gap intervals."""
    if t_s.size < 2:
        return 0.0
    a = np.abs(deviation)
    pieces = 0.5 * (a[1:] + a[:-1]) * np.diff(t_s)
    return float(pieces[~is_gap].sum())


def lateral_stats(values: np.ndarray, band_m: float, prefix: str) -> dict[str, Any]:
    """``{prefix}_mean_m`` ... ``{prefix}_samples`` of lateral offsets (None for an empty series)."""
    n = int(values.size)
    if n == 0:
        return {
            f"{prefix}_mean_m": None,
            f"{prefix}_std_m": None,
            f"{prefix}_max_abs_m": None,
            f"{prefix}_within_band_share": None,
            f"{prefix}_final_m": None,
            f"{prefix}_samples": 0,
        }
    return {
        f"{prefix}_mean_m": float(values.mean()),
        f"{prefix}_std_m": float(values.std(ddof=0)),
        f"{prefix}_max_abs_m": float(np.abs(values).max()),
        f"{prefix}_within_band_share": float((np.abs(values) <= band_m).mean()),
        f"{prefix}_final_m": float(values[-1]),
        f"{prefix}_samples": n,
    }


def in_span(frame: pd.DataFrame, start: float | None, end: float | None) -> pd.DataFrame:
    """The rows with ``start <= t_s <= end``; none when the span is empty (``start`` None)."""
    if start is None or end is None or frame.empty:
        return frame.iloc[0:0]
    t = frame["t_s"].to_numpy(dtype=float)
    return frame[(t >= start) & (t <= end)]


def alpha3_history(plans: pd.DataFrame) -> pd.DataFrame:
    """``t_s, alpha3_deg`` of the plans with status OK / ONE_SIDE and a finite alpha3, in stamp order."""
    if plans.empty:
        return pd.DataFrame({"t_s": np.zeros(0), "alpha3_deg": np.zeros(0)})
    p = plans.sort_values(["stamp_ns", "seq"], kind="stable") if "seq" in plans else plans.sort_values("stamp_ns")
    p = p[p["status"].isin(GOOD_PLAN) & np.isfinite(p["alpha3_deg"].to_numpy(dtype=float))]
    return pd.DataFrame({"t_s": p["t_s"].to_numpy(dtype=float), "alpha3_deg": p["alpha3_deg"].to_numpy(dtype=float)})


def alpha3_summary(hist: pd.DataFrame) -> tuple[float | None, float | None]:
    """The first alpha3 of a history and when it settles under 1 deg for good (None, None if empty)."""
    if hist.empty:
        return None, None
    a = hist["alpha3_deg"].to_numpy(dtype=float)
    return float(a[0]), settle_time(hist["t_s"].to_numpy(dtype=float), a, 1.0, strict=True)


def saturation(thrusters: pd.DataFrame) -> dict[str, Any]:
    """``thruster_samples`` and the shares of commands saturated / yaw-saturated (None without commands)."""
    if not len(thrusters):
        return {"thruster_samples": 0, "saturation_share": None, "yaw_saturation_share": None}
    return {
        "thruster_samples": int(len(thrusters)),
        "saturation_share": float(thrusters["saturated"].astype(bool).mean()),
        "yaw_saturation_share": float(thrusters["yaw_saturated"].astype(bool).mean()),
    }


def sonar_validity(ranges: pd.DataFrame) -> dict[str, float | None]:
    """Per probe, the share of readings that are finite and within their own [min, max]."""
    out: dict[str, float | None] = {}
    for probe in PROBES:
        rows = ranges[ranges["probe"] == probe] if not ranges.empty else ranges
        if rows.empty:
            out[f"sonar_valid_share_{probe}"] = None
            continue
        r = rows["range_m"].to_numpy(dtype=float)
        lo = rows["min_range_m"].to_numpy(dtype=float)
        hi = rows["max_range_m"].to_numpy(dtype=float)
        with np.errstate(invalid="ignore"):
            valid = np.isfinite(r) & (r >= lo) & (r <= hi)
        out[f"sonar_valid_share_{probe}"] = float(valid.mean())
    return out
