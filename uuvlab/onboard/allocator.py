"""Heading-priority thrust allocation (Eqs. 9-12).

Geometry is data: each thruster is a column of B given as signs of
(cos a, sin a, r). The pseudo-inverse ``B^T (B B^T)^-1`` is worked out once
per configuration with a few lines of stdlib arithmetic.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import List, Sequence, Tuple

from .config import AllocatorConfig
from .messages import ThrusterCommand

#: Eq. 10, column by column: T1 (c, s, r), T2 (c, -s, -r), T3 (c, s, -r), T4 (c, -s, r).
THRUSTER_SIGNS: Tuple[Tuple[int, int, int], ...] = ((1, 1, 1), (1, -1, -1), (1, 1, -1), (1, -1, 1))

Matrix = List[List[float]]


def b_matrix(config: AllocatorConfig) -> Matrix:
    """The 3x4 matrix B of Eq. 10 mapping (T1..T4) to (Fx, Fy, N)."""
    a = math.radians(config.thruster_angle_deg)
    unit = (math.cos(a), math.sin(a), config.moment_arm_m)
    return [[sign[row] * unit[row] for sign in THRUSTER_SIGNS] for row in range(3)]


def _inverse3(m: Matrix) -> Matrix:
    """Inverse of a 3x3 matrix by its adjugate."""
    (a, b, c), (d, e, f), (g, h, i) = m
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if det == 0.0:
        raise ValueError("thruster geometry is singular: B B^T has no inverse")
    adj = [
        [e * i - f * h, c * h - b * i, b * f - c * e],
        [f * g - d * i, a * i - c * g, c * d - a * f],
        [d * h - e * g, b * g - a * h, a * e - b * d],
    ]
    return [[v / det for v in row] for row in adj]


def pseudo_inverse(b: Sequence[Sequence[float]]) -> Matrix:
    """Right pseudo-inverse ``B^T (B B^T)^-1`` (4x3) of a full-rank 3x4 B."""
    cols = len(b[0])
    bbt = [[sum(b[r][k] * b[s][k] for k in range(cols)) for s in range(3)] for r in range(3)]
    inv = _inverse3(bbt)
    return [[sum(b[r][k] * inv[r][s] for r in range(3)) for s in range(3)] for k in range(cols)]


class ThrustAllocator:
    """Allocates (Fx, Fy, N) to four thrusters, keeping N whenever N alone fits."""

    def __init__(self, config: AllocatorConfig) -> None:
        self.config = config
        pinv = pseudo_inverse(b_matrix(config))
        self._force = tuple((row[0], row[1]) for row in pinv)
        self._yaw = tuple(row[2] for row in pinv)

    def allocate(self, fx_n: float, fy_n: float, yaw_moment_nm: float, stamp_ns: int = 0) -> ThrusterCommand:
        """Thrusts for the wrench, surge and sway scaled down as Eq. 12 asks."""
        cfg = self.config
        t_max = cfg.max_thrust_n
        f = [cx * fx_n + cy * fy_n for cx, cy in self._force]
        n = [cn * yaw_moment_nm for cn in self._yaw]
        yaw_saturated = False
        n_peak = max(map(abs, n))
        if n_peak > t_max:
            shrink = t_max / n_peak
            n = [v * shrink for v in n]
            n_peak = t_max
            yaw_saturated = True
        t = [fi + ni for fi, ni in zip(f, n)]
        scale = 1.0
        if max(map(abs, t)) > t_max:
            t, scale = self._reduce(f, n, n_peak, t_max)
        # Every path ends here, so |T_i| <= T_max holds exactly: the shrink of yaw
        # above and the closed forms in _reduce can each overshoot by an ulp.
        t = [t_max if v > t_max else (-t_max if v < -t_max else v) for v in t]
        saturated = yaw_saturated or scale < 1.0
        return ThrusterCommand((t[0], t[1], t[2], t[3]), scale, saturated, yaw_saturated, stamp_ns)

    def _reduce(self, f: List[float], n: List[float], n_peak: float, t_max: float) -> Tuple[List[float], float]:
        """Heading priority (Eq. 12): scale surge and sway until every thrust fits (allocate clips)."""
        cfg = self.config
        if n_peak >= t_max * (1.0 - 1e-12):
            for fi, ni in zip(f, n):
                if fi * ni > 0.0 and abs(ni) >= t_max * (1.0 - 1e-12):
                    # A thruster is at its limit on yaw alone and surge/sway would push
                    # it further: no k > 0 fits (halving would only "fit" by rounding).
                    return list(n), 0.0
        if cfg.mode == "exact":
            scale = 1.0
            for fi, ni in zip(f, n):
                if fi > 0.0:
                    scale = min(scale, (t_max - ni) / fi)
                elif fi < 0.0:
                    scale = min(scale, (t_max + ni) / -fi)
            scale = max(scale, 0.0)
            t = [scale * fi + ni for fi, ni in zip(f, n)]
        else:
            scale = 1.0
            t = [fi + ni for fi, ni in zip(f, n)]
            reductions = 0
            while max(map(abs, t)) > t_max:
                if reductions == cfg.max_reductions:
                    return list(n), 0.0
                scale *= cfg.reduction_k
                reductions += 1
                t = [scale * fi + ni for fi, ni in zip(f, n)]
        return t, scale


@lru_cache(maxsize=32)
def _allocator(config: AllocatorConfig) -> ThrustAllocator:
    return ThrustAllocator(config)


def allocate_thrust(fx_n: float, fy_n: float, yaw_moment_nm: float, config: AllocatorConfig) -> ThrusterCommand:
    """Heading-priority allocation of one wrench (see ``ThrustAllocator``)."""
    return _allocator(config).allocate(fx_n, fy_n, yaw_moment_nm)


def wrench(thrust_n: Sequence[float], config: AllocatorConfig) -> Tuple[float, float, float]:
    """(Fx, Fy, N) that thrusts T1..T4 produce: ``B T`` (Eq. 10)."""
    b = b_matrix(config)
    fx, fy, n = (sum(row[k] * thrust_n[k] for k in range(4)) for row in b)
    return fx, fy, n
