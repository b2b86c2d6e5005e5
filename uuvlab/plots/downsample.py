"""Downsampling of the visible window of a time series, for plots of long logs.

A browser draws a few thousand points per trace without effort; a one-hour
log has 72 000 compass readings. ``window`` cuts a series to the visible
time range, then ``minmax`` (every bucket keeps its lowest and highest
sample: spikes survive) or ``lttb`` (Largest-Triangle-Three-Buckets,
Steinarsson 2013: the shape survives) brings it under a point budget.
Both return indices into the input, so companion columns follow.
"""

from __future__ import annotations

import numpy as np

#: Points per trace a plot is given by default.
DEFAULT_POINTS = 2000


def window(t_s: np.ndarray, t0: float | None, t1: float | None) -> np.ndarray:
    """Indices of the samples with ``t0 <= t <= t1`` (a bound of None is open), in order."""
    t = np.asarray(t_s, dtype=float)
    mask = np.ones(t.shape, dtype=bool)
    if t0 is not None:
        mask &= t >= t0
    if t1 is not None:
        mask &= t <= t1
    return np.flatnonzero(mask)


def minmax(y: np.ndarray, n_out: int) -> np.ndarray:
    """Indices keeping the min and the max of each of ``n_out // 2`` equal-count buckets.

    First and last samples are always kept; NaNs are never chosen as a bucket's
    extreme unless the bucket is all NaN. Fewer samples than ``n_out``: all.
    """
    y = np.asarray(y, dtype=float)
    n = y.size
    if n <= max(n_out, 2):
        return np.arange(n)
    buckets = max((n_out - 2) // 2, 1)
    edges = np.linspace(1, n - 1, buckets + 1).astype(np.int64)
    starts, ends = edges[:-1], edges[1:]
    keep = ends > starts
    starts, ends = starts[keep], ends[keep]
    # every bucket as one row of indices (the shorter ones padded with their own last index, which
    # changes no argmin / argmax: numpy takes the first occurrence), so one vectorised pass does all
    width = int((ends - starts).max())
    rows = np.minimum(starts[:, None] + np.arange(width)[None, :], ends[:, None] - 1)
    lo = np.take_along_axis(rows, np.argmin(np.where(np.isnan(y), np.inf, y)[rows], axis=1)[:, None], axis=1)
    hi = np.take_along_axis(rows, np.argmax(np.where(np.isnan(y), -np.inf, y)[rows], axis=1)[:, None], axis=1)
    out = np.concatenate(([0], lo.ravel(), hi.ravel(), [n - 1]))
    return np.unique(out.astype(np.int64))


def lttb(x: np.ndarray, y: np.ndarray, n_out: int) -> np.ndarray:
    """Indices chosen by Largest-Triangle-Three-Buckets (first and last kept).

    NaN values are treated as 0 for the area test (a gap stays visible only
    with ``minmax``). Fewer samples than ``n_out``: all.
    """
    x = np.asarray(x, dtype=float)
    y = np.nan_to_num(np.asarray(y, dtype=float))
    n = x.size
    if n <= max(n_out, 3):
        return np.arange(n)
    edges = np.linspace(1, n - 1, n_out - 1).astype(np.int64)
    out = np.empty(n_out, dtype=np.int64)
    out[0], out[-1] = 0, n - 1
    a = 0
    for k in range(n_out - 2):
        lo, hi = edges[k], max(edges[k + 1], edges[k] + 1)
        nlo, nhi = edges[k + 1], edges[k + 2] if k + 2 < len(edges) else n
        nhi = max(nhi, nlo + 1)
        cx, cy = x[nlo:nhi].mean(), y[nlo:nhi].mean()
        area = np.abs((x[a] - cx) * (y[lo:hi] - y[a]) - (x[a] - x[lo:hi]) * (cy - y[a]))
        a = lo + int(np.argmax(area))
        out[k + 1] = a
    return np.unique(out)


def visible(
    t_s: np.ndarray,
    y: np.ndarray,
    t0: float | None = None,
    t1: float | None = None,
    max_points: int = DEFAULT_POINTS,
    method: str = "minmax",
) -> np.ndarray:
    """Indices of the samples to draw: the visible window, then under ``max_points``."""
    idx = window(t_s, t0, t1)
    if idx.size <= max_points:
        return idx
    yy = np.asarray(y)[idx]
    if method == "lttb":
        sub = lttb(np.asarray(t_s, dtype=float)[idx], yy, max_points)
    elif method == "minmax":
        sub = minmax(yy, max_points)
    else:
        raise ValueError(f"unknown downsampling method {method!r} (minmax, lttb)")
    chosen: np.ndarray = idx[sub]
    return chosen


def span(t_s: np.ndarray) -> tuple[float, float]:
    """First and last time of a series (0, 0 when empty)."""
    t = np.asarray(t_s, dtype=float)
    return (float(np.nanmin(t)), float(np.nanmax(t))) if t.size else (0.0, 0.0)
