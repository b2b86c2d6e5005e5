"""The yaw row's inner loops, compiled (numba): the heading over segments and the one-step predictor.

``uuvlab.resim.yawfit`` spent nine tenths of an identification in these two loops, written
in numpy over tiny arrays (one RK4 step of a few hundred segments at a time, one predictor
step of seven parameter sets at a time): Python's per-operation cost, not arithmetic. The
same operations in the same order, compiled, give the same numbers (to rounding: numpy's
vector loops and these scalar ones may round a sum differently) some thirty times faster,
so ``world="log"`` costs a few replays, not thirty (issue 23).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

Array = npt.NDArray[np.float64]


@njit(cache=True)
def _rk4(
    psi: float, r: float, dt: float, n: float, m: float, nr: float, nrr: float, d: float, steps: int
) -> tuple[float, float]:
    """``steps`` RK4 steps of the yaw row over ``dt`` with the moment ``n`` held (scalar)."""
    h = dt / steps
    for _ in range(steps):
        r1 = r
        k1 = (n + d - nr * r1 - nrr * abs(r1) * r1) / m
        r2 = r + 0.5 * h * k1
        k2 = (n + d - nr * r2 - nrr * abs(r2) * r2) / m
        r3 = r + 0.5 * h * k2
        k3 = (n + d - nr * r3 - nrr * abs(r3) * r3) / m
        r4 = r + h * k3
        k4 = (n + d - nr * r4 - nrr * abs(r4) * r4) / m
        psi = psi + h / 6.0 * (r1 + 2.0 * r2 + 2.0 * r3 + r4)
        r = r + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return psi, r


@njit(cache=True)
def simulate_segments(
    h: Array, sw: Array, n0: Array, n1: Array, theta: Array, dist: Array, psi0: Array, r0: Array, substeps: int
) -> Array:
    """Headings (P, nseg, S+1): each segment from its start with the moments held (``yawfit.simulate_heading``)."""
    p_count, nseg, width = theta.shape[0], h.shape[0], h.shape[1]
    out = np.empty((p_count, nseg, width + 1))
    for p in range(p_count):
        m, nr, nrr = theta[p, 0], theta[p, 1], theta[p, 2]
        for s in range(nseg):
            psi, r, d = psi0[p, s], r0[p, s], dist[p, s]
            out[p, s, 0] = psi
            for j in range(width):
                psi, r = _rk4(psi, r, sw[s, j], n0[s, j], m, nr, nrr, d, 1)
                psi, r = _rk4(psi, r, h[s, j] - sw[s, j], n1[s, j], m, nr, nrr, d, substeps)
                out[p, s, j + 1] = psi
    return out


@njit(cache=True)
def innovations(
    t_s: Array,
    y: Array,
    usable: npt.NDArray[np.bool_],
    n_before: Array,
    n_after: Array,
    switch: Array,
    th: Array,
    decay: float,
    offset_nm: float,
    burn_in: int,
) -> Array:
    """One-step innovations (P, n+1), NaN where not scored (``yawfit.predict_innovations``, compiled)."""
    n, p_count = len(usable), th.shape[0]
    out = np.full((p_count, n + 1), np.nan)
    for p in range(p_count):
        m, nr, nrr, k_psi, k_r, k_d = th[p, 0], th[p, 1], th[p, 2], th[p, 3], th[p, 4], th[p, 5]
        psi, r, d = y[0], (y[1] - y[0]) / (t_s[1] - t_s[0]), 0.0
        since = 0
        for k in range(n + 1):
            e = y[k] - psi
            if since >= burn_in:
                out[p, k] = e
            if k == n:
                break
            psi, r, d = psi + k_psi * e, r + k_r * e, d + k_d * e
            hk = t_s[k + 1] - t_s[k]
            if not usable[k]:
                psi, r, since = y[k + 1], (y[k + 1] - y[k]) / hk, 0
                continue
            dd = d + offset_nm
            if switch[k] > 0:
                dt = switch[k]
                a1 = (n_before[k] + dd - nr * r - nrr * abs(r) * r) / m
                rm = r + 0.5 * dt * a1
                a2 = (n_before[k] + dd - nr * rm - nrr * abs(rm) * rm) / m
                psi, r = psi + dt * rm, r + dt * a2
            rest = hk - switch[k]
            psi, r = _rk4(psi, r, rest, n_after[k], m, nr, nrr, dd, max(1, math.ceil(rest / 0.05 - 1e-9)))
            d, since = d * decay, since + 1
    return out
