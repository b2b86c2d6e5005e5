"""The simulated world between two node decisions, compiled (numba): dynamics, current, gusts, sensors.

``uuvlab.sim.fastloop`` drives it. Every expression is the one of the pure-Python
simulator it stands in for (``vehicle.Dynamics.step``, ``ClosedLoop.advance`` and
``current_at``, ``Tunnel.locate`` and ``ray_distance``, ``SonarModel.mount_point``
and ``measure``, ``CompassModel.measure``), in the same operand order, with the
same libm calls: numba emits IEEE operations one for one (no fused multiply-add,
no reassociation without ``fastmath``), so the records are the same bits (the
tests compare both engines record for record). The one difference in kind:
``math.hypot`` is the C library's here and CPython's own there; it only ranks
the distances to the segments of a bent tunnel.

Arrays, not objects, cross the boundary: the world state (``fs``: x, y, heading,
u, v, r, Fx, Fy, N; ``ist``: now, next event, first and end of the pending thrust
changes), the run's constants (``c``, indexed by the ``C_*`` names below), the
static events and the outputs.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numba.extending import overload

from uuvlab.onboard import wrap360

_NS = 1_000_000_000

# Indices into the constants array ``c``.
C_MX, C_MY, C_MPSI, C_MXY, C_XU, C_XUU, C_YV, C_YVV, C_NR, C_NRR = range(10)
C_HOLD, C_YAW_DIST, C_CROSS, C_ALONG, C_VAR, C_PERIOD, C_STILL = range(10, 17)
C_SEP, C_LOFF, C_MINR, C_MAXR, C_SCALE, C_SNOISE, C_CBIAS, C_CNOISE = range(17, 25)
N_CONSTANTS = 25

#: Static event kinds the world acts on (the others only cut the integration step).
CUT, COMPASS_SAMPLE, PROBE_SAMPLE = 0, 1, 2


@overload(math.fmod)
def _fmod(x: float, y: float) -> Any:
    """``math.fmod`` in compiled code (numba has no lowering of its own): fmod is exact, so any
    correct one gives the bits CPython's gives."""

    def impl(x: float, y: float) -> float:
        r: float = np.fmod(x, y)
        return r

    return impl


# Angle wrapping is onboard's own function, compiled as it is.
_wrap360 = njit(cache=True)(wrap360)


@njit(cache=True)
def _rates(c: np.ndarray, free: bool, u: float, v: float, r: float, fx: float, fy: float, n: float) -> tuple:  # type: ignore[type-arg]  # numba tuple
    du = dv = 0.0
    if free:
        du = (c[C_MY] * v * r - c[C_XU] * u - c[C_XUU] * u * abs(u) + fx) / c[C_MX]
        dv = (-c[C_MX] * u * r - c[C_YV] * v - c[C_YVV] * v * abs(v) + fy) / c[C_MY]
    dr = (c[C_MXY] * u * v - c[C_NR] * r - c[C_NRR] * r * abs(r) + n) / c[C_MPSI]
    return du, dv, dr


@njit(cache=True)
def step(c: np.ndarray, s: np.ndarray, h: float, fx: float, fy: float, n: float, cx: float, cy: float) -> None:
    """One RK4 step of ``h`` s on ``s[:6]`` in place (``Dynamics.step``)."""
    x, y, hd, u, v, r = s[0], s[1], s[2], s[3], s[4], s[5]
    hold = c[C_HOLD]
    free = hold != hold
    if not free:
        u, v = hold, 0.0
    psi = math.radians(hd)
    half = 0.5 * h
    du1, dv1, dr1 = _rates(c, free, u, v, r, fx, fy, n)
    cs, sn = math.cos(psi), math.sin(psi)
    dx1, dy1, dp1 = u * sn + v * cs + cx, u * cs - v * sn + cy, r
    u2, v2, r2, p2 = u + half * du1, v + half * dv1, r + half * dr1, psi + half * dp1
    du2, dv2, dr2 = _rates(c, free, u2, v2, r2, fx, fy, n)
    cs, sn = math.cos(p2), math.sin(p2)
    dx2, dy2, dp2 = u2 * sn + v2 * cs + cx, u2 * cs - v2 * sn + cy, r2
    u3, v3, r3, p3 = u + half * du2, v + half * dv2, r + half * dr2, psi + half * dp2
    du3, dv3, dr3 = _rates(c, free, u3, v3, r3, fx, fy, n)
    cs, sn = math.cos(p3), math.sin(p3)
    dx3, dy3, dp3 = u3 * sn + v3 * cs + cx, u3 * cs - v3 * sn + cy, r3
    u4, v4, r4, p4 = u + h * du3, v + h * dv3, r + h * dr3, psi + h * dp3
    du4, dv4, dr4 = _rates(c, free, u4, v4, r4, fx, fy, n)
    cs, sn = math.cos(p4), math.sin(p4)
    dx4, dy4 = u4 * sn + v4 * cs + cx, u4 * cs - v4 * sn + cy
    w = h / 6.0
    s[0] = x + w * (dx1 + 2.0 * dx2 + 2.0 * dx3 + dx4)
    s[1] = y + w * (dy1 + 2.0 * dy2 + 2.0 * dy3 + dy4)
    s[2] = _wrap360(math.degrees(psi + w * (dp1 + 2.0 * dp2 + 2.0 * dp3 + r4)))
    s[3] = u + w * (du1 + 2.0 * du2 + 2.0 * du3 + du4)
    s[4] = v + w * (dv1 + 2.0 * dv2 + 2.0 * dv3 + dv4)
    s[5] = r + w * (dr1 + 2.0 * dr2 + 2.0 * dr3 + dr4)


@njit(cache=True)
def locate(segs: np.ndarray, px: float, py: float) -> tuple:  # type: ignore[type-arg]  # numba tuple
    """(segment index, station, lateral offset) of a point (``Tunnel.locate``)."""
    last = segs.shape[0] - 1
    best_d, best_i, best_st, best_lat = math.inf, -1, 0.0, 0.0
    for i in range(segs.shape[0]):
        sx, sy, dx, dy, length, s0 = segs[i, 0], segs[i, 1], segs[i, 2], segs[i, 3], segs[i, 4], segs[i, 5]
        rx, ry = px - sx, py - sy
        along = rx * dx + ry * dy
        lo = -math.inf if i == 0 else 0.0
        hi = math.inf if i == last else length
        a = min(max(along, lo), hi)
        qx, qy = sx + a * dx, sy + a * dy
        dist = math.hypot(px - qx, py - qy)
        if best_i < 0 or dist < best_d:
            best_d, best_i, best_st, best_lat = dist, i, s0 + a, rx * dy - ry * dx
    return best_i, best_st, best_lat


@njit(cache=True)
def ray_distance(walls: np.ndarray, ox: float, oy: float, heading_deg: float) -> float:
    """Distance along a compass direction to the first wall, inf if none (``Tunnel.ray_distance``)."""
    a = math.radians(heading_deg)
    ux, uy = math.sin(a), math.cos(a)
    best = math.inf
    for k in range(walls.shape[0]):
        ax, ay, bx, by = walls[k, 0], walls[k, 1], walls[k, 2], walls[k, 3]
        ex, ey = bx - ax, by - ay
        denom = ux * ey - uy * ex
        if denom == 0.0:
            continue
        wx, wy = ax - ox, ay - oy
        t = (wx * ey - wy * ex) / denom
        sv = (wx * uy - wy * ux) / denom
        if t > 0.0 and -1e-12 <= sv <= 1.0 + 1e-12 and t < best:
            best = t
    return best


@njit(cache=True)
def _current(c: np.ndarray, segs: np.ndarray, units: np.ndarray, t_ns: int, x: float, y: float) -> tuple:  # type: ignore[type-arg]  # numba tuple
    t_s = t_ns / _NS
    cross = c[C_CROSS] + c[C_VAR] * math.sin(2.0 * math.pi * t_s / c[C_PERIOD])
    i = 0 if segs.shape[0] == 1 else locate(segs, x, y)[0]
    ax, ay = units[i, 0], units[i, 1]
    rx, ry = ay, -ax
    return cross * rx + c[C_ALONG] * ax, cross * ry + c[C_ALONG] * ay


@njit(cache=True)
def advance(
    c: np.ndarray, fs: np.ndarray, ist: np.ndarray, to_ns: int, step_ns: int,
    gust: np.ndarray, segs: np.ndarray, units: np.ndarray,
) -> None:  # fmt: skip
    """Integrate to ``to_ns``: fixed steps on a global grid, cut at events (``ClosedLoop.advance``)."""
    now = ist[0]
    if now >= to_ns:
        return
    fx, fy, n = fs[6], fs[7], fs[8]
    if c[C_YAW_DIST] != 0.0:
        n += c[C_YAW_DIST]
    still = c[C_STILL] != 0.0
    while now < to_ns:
        cell = now // step_ns
        stop = min(to_ns, (cell + 1) * step_ns)
        g = n + gust[cell]
        cx, cy = 0.0, 0.0
        if not still:
            cx, cy = _current(c, segs, units, now, fs[0], fs[1])
        step(c, fs, (stop - now) / _NS, fx, fy, g, cx, cy)
        now = stop
    ist[0] = now


@njit(cache=True)
def gust_table(std_nm: float, a: float, b: float, z: np.ndarray) -> np.ndarray:
    """The Gauss-Markov moment of every internal step (``runner._Gusts`` from the same draws)."""
    out = np.empty(z.shape[0])
    value = std_nm * z[0]
    out[0] = value
    for k in range(1, z.shape[0]):
        value = a * value + b * z[k]
        out[k] = value
    return out


@njit(cache=True)
def _sample_probe(c: np.ndarray, fs: np.ndarray, walls: np.ndarray, along: float, side: float, z: float) -> float:
    hd = fs[2]
    a = math.radians(hd)
    fx, fy = math.sin(a), math.cos(a)
    rx, ry = fy, -fx
    ao = along * 0.5 * c[C_SEP]
    o = side * c[C_LOFF]
    true_m = ray_distance(walls, fs[0] + ao * fx + o * rx, fs[1] + ao * fy + o * ry, _wrap360(hd + 90.0 * side))
    noise = c[C_SNOISE] * z
    if not math.isfinite(true_m):
        return math.inf
    reported = true_m * c[C_SCALE] + noise
    if reported > c[C_MAXR]:
        return math.inf
    if reported < c[C_MINR]:
        return -math.inf
    return float(np.float32(reported))


@njit(cache=True)
def run_world(
    c: np.ndarray, fs: np.ndarray, ist: np.ndarray, last_j: int, step_ns: int,
    ev_t: np.ndarray, ev_kind: np.ndarray, ev_ref: np.ndarray,
    pend_t: np.ndarray, pend_w: np.ndarray, gust: np.ndarray, segs: np.ndarray, units: np.ndarray,
    walls: np.ndarray, zc: np.ndarray, compass_out: np.ndarray, truth_out: np.ndarray,
    zs: np.ndarray, probe_of: np.ndarray, places: np.ndarray, probe_out: np.ndarray,
) -> None:  # fmt: skip
    """Handle the static events ``ist[1]..last_j`` and the thrust changes due before them.

    A pending thrust change (``pend_t``, ``pend_w``: time and wrench, FIFO from ``ist[2]``
    to ``ist[3]``) is applied before any static event of its nanosecond, as the event
    queue orders an APPLY. Compass samples fill ``compass_out`` (reading) and
    ``truth_out`` (x, y, heading, lateral offset, station, u, v, yaw rate deg/s); probe
    samples fill ``probe_out`` (the float32 range the message carries) for probe
    ``probe_of[k]``, placed at ``places[probe]`` ((+1 bow / -1 stern, +1 right / -1 left)).
    """
    j = ist[1]
    while j <= last_j:
        t = ev_t[j]
        while ist[2] < ist[3] and pend_t[ist[2]] <= t:
            k = ist[2]
            advance(c, fs, ist, pend_t[k], step_ns, gust, segs, units)
            fs[6], fs[7], fs[8] = pend_w[k, 0], pend_w[k, 1], pend_w[k, 2]
            ist[2] = k + 1
        advance(c, fs, ist, t, step_ns, gust, segs, units)
        kind = ev_kind[j]
        if kind == COMPASS_SAMPLE:
            k = ev_ref[j]
            compass_out[k] = _wrap360(fs[2] + c[C_CBIAS] + c[C_CNOISE] * zc[k])
            _i, station, lateral = locate(segs, fs[0], fs[1])
            truth_out[k, 0], truth_out[k, 1], truth_out[k, 2] = fs[0], fs[1], fs[2]
            truth_out[k, 3], truth_out[k, 4] = lateral, station
            truth_out[k, 5], truth_out[k, 6], truth_out[k, 7] = fs[3], fs[4], math.degrees(fs[5])
        elif kind == PROBE_SAMPLE:
            k = ev_ref[j]
            p = probe_of[k]
            probe_out[k] = _sample_probe(c, fs, walls, places[p, 0], places[p, 1], zs[k])
        j += 1
    ist[1] = j
