"""3-DOF horizontal-plane dynamics of the vehicle (the paper's Eq. 8).

State: position (east ``x_m``, north ``y_m``), compass heading, and the body
velocities surge ``u`` (forward), sway ``v`` (to starboard) and yaw rate ``r``
(clockwise, so a positive yaw moment turns right, as DESIGN 2 has it).

Eq. 8 is written for the velocity relative to the water. With a water current
the vehicle is integrated in relative velocity and moved over ground by the
relative velocity plus the current: for a constant (or slowly varying),
irrotational current this is the usual relative-velocity form of Fossen's
model, and it is why a cross current makes the vehicle crab.

``M_psi`` is the yaw inertia plus the added yaw inertia (the paper's
``m - X_rdot`` is a misprint).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

from uuvlab.onboard import wrap360


@dataclass(frozen=True)
class VehicleParams:
    """BlueROV2 heavy, von Benzon et al. (JMSE 10(12) 1898, 2022); DESIGN 5.

    Damping coefficients are magnitudes (the force opposes the motion):
    ``X_u u + X_uu u|u|`` and likewise for sway and yaw.
    """

    mass_kg: float = 13.5
    yaw_inertia_kgm2: float = 0.37
    added_mass_surge_kg: float = 6.36
    added_mass_sway_kg: float = 7.12
    added_inertia_yaw_kgm2: float = 0.22
    linear_damping_surge: float = 13.7  # N·s/m
    linear_damping_sway: float = 0.0  # N·s/m
    linear_damping_yaw: float = 0.0  # N·m·s/rad
    quadratic_damping_surge: float = 141.0  # N·s²/m²
    quadratic_damping_sway: float = 217.0  # N·s²/m²
    quadratic_damping_yaw: float = 1.5  # N·m·s²/rad²

    @property
    def m_x(self) -> float:
        """Surge inertia with added mass, kg."""
        return self.mass_kg + self.added_mass_surge_kg

    @property
    def m_y(self) -> float:
        """Sway inertia with added mass, kg."""
        return self.mass_kg + self.added_mass_sway_kg

    @property
    def m_psi(self) -> float:
        """Yaw inertia with added inertia, kg·m²."""
        return self.yaw_inertia_kgm2 + self.added_inertia_yaw_kgm2


@dataclass(frozen=True)
class VehicleState:
    """Pose over ground and body velocities relative to the water."""

    x_m: float = 0.0
    y_m: float = 0.0
    heading_deg: float = 0.0
    surge_mps: float = 0.0
    sway_mps: float = 0.0
    yaw_rate_rps: float = 0.0

    @property
    def yaw_rate_dps(self) -> float:
        """Yaw rate in degrees per second (+ clockwise)."""
        return math.degrees(self.yaw_rate_rps)


Vec6 = tuple[float, float, float, float, float, float]


def body_accelerations(
    p: VehicleParams, u: float, v: float, r: float, fx_n: float, fy_n: float, n_nm: float
) -> tuple[float, float, float]:
    """Eq. 8: (u_dot, v_dot, r_dot) for body velocities (relative to the water) and a wrench."""
    mx, my, mpsi = p.m_x, p.m_y, p.m_psi
    du = (my * v * r - p.linear_damping_surge * u - p.quadratic_damping_surge * u * abs(u) + fx_n) / mx
    dv = (-mx * u * r - p.linear_damping_sway * v - p.quadratic_damping_sway * v * abs(v) + fy_n) / my
    dr = ((mx - my) * u * v - p.linear_damping_yaw * r - p.quadratic_damping_yaw * r * abs(r) + n_nm) / mpsi
    return du, dv, dr


class Dynamics:
    """Eq. 8 with its constants worked out once, stepped on plain floats.

    This is the simulator's inner loop (a hundred steps per simulated second),
    so one step is one call with no tuples, dataclasses or arrays inside. Every
    expression keeps the operand order of ``body_accelerations`` and of the
    textbook RK4 sum, so the results are the same floats bit for bit as the
    generic form (the committed datasets are compared bit for bit).
    """

    __slots__ = ("mx", "my", "mpsi", "mxy", "xu", "xuu", "yv", "yvv", "nr", "nrr")

    def __init__(self, p: VehicleParams) -> None:
        self.mx, self.my, self.mpsi = p.m_x, p.m_y, p.m_psi
        self.mxy = self.mx - self.my
        self.xu, self.xuu = p.linear_damping_surge, p.quadratic_damping_surge
        self.yv, self.yvv = p.linear_damping_sway, p.quadratic_damping_sway
        self.nr, self.nrr = p.linear_damping_yaw, p.quadratic_damping_yaw

    def step(
        self, x: float, y: float, heading_deg: float, u: float, v: float, r: float,
        h: float, fx: float, fy: float, n: float, cx: float, cy: float, hold: float,
    ) -> Vec6:  # fmt: skip
        """One RK4 step of ``h`` s; returns (x, y, heading_deg, u, v, r). Arguments as for ``rk4_step``."""
        mx, my, mpsi, mxy = self.mx, self.my, self.mpsi, self.mxy
        xu, xuu, yv, yvv, nr, nrr = self.xu, self.xuu, self.yv, self.yvv, self.nr, self.nrr
        cos, sin = math.cos, math.sin
        free = hold != hold  # NaN: surge and sway are dynamic; else pinned (paper mode), yaw stays dynamic
        if not free:
            u, v = hold, 0.0
        psi = math.radians(heading_deg)
        half = 0.5 * h
        du1 = dv1 = du2 = dv2 = du3 = dv3 = du4 = dv4 = 0.0
        # Stage 1 at the start. Position does not enter the rates, so its stage values are never formed.
        if free:
            du1 = (my * v * r - xu * u - xuu * u * abs(u) + fx) / mx
            dv1 = (-mx * u * r - yv * v - yvv * v * abs(v) + fy) / my
        dr1 = (mxy * u * v - nr * r - nrr * r * abs(r) + n) / mpsi
        c, s = cos(psi), sin(psi)
        dx1, dy1, dp1 = u * s + v * c + cx, u * c - v * s + cy, r
        # Stage 2 at the midpoint along stage 1's rates.
        u2, v2, r2, p2 = u + half * du1, v + half * dv1, r + half * dr1, psi + half * dp1
        if free:
            du2 = (my * v2 * r2 - xu * u2 - xuu * u2 * abs(u2) + fx) / mx
            dv2 = (-mx * u2 * r2 - yv * v2 - yvv * v2 * abs(v2) + fy) / my
        dr2 = (mxy * u2 * v2 - nr * r2 - nrr * r2 * abs(r2) + n) / mpsi
        c, s = cos(p2), sin(p2)
        dx2, dy2, dp2 = u2 * s + v2 * c + cx, u2 * c - v2 * s + cy, r2
        # Stage 3 at the midpoint along stage 2's rates.
        u3, v3, r3, p3 = u + half * du2, v + half * dv2, r + half * dr2, psi + half * dp2
        if free:
            du3 = (my * v3 * r3 - xu * u3 - xuu * u3 * abs(u3) + fx) / mx
            dv3 = (-mx * u3 * r3 - yv * v3 - yvv * v3 * abs(v3) + fy) / my
        dr3 = (mxy * u3 * v3 - nr * r3 - nrr * r3 * abs(r3) + n) / mpsi
        c, s = cos(p3), sin(p3)
        dx3, dy3, dp3 = u3 * s + v3 * c + cx, u3 * c - v3 * s + cy, r3
        # Stage 4 at the end along stage 3's rates.
        u4, v4, r4, p4 = u + h * du3, v + h * dv3, r + h * dr3, psi + h * dp3
        if free:
            du4 = (my * v4 * r4 - xu * u4 - xuu * u4 * abs(u4) + fx) / mx
            dv4 = (-mx * u4 * r4 - yv * v4 - yvv * v4 * abs(v4) + fy) / my
        dr4 = (mxy * u4 * v4 - nr * r4 - nrr * r4 * abs(r4) + n) / mpsi
        c, s = cos(p4), sin(p4)
        dx4, dy4 = u4 * s + v4 * c + cx, u4 * c - v4 * s + cy
        w = h / 6.0
        return (
            x + w * (dx1 + 2.0 * dx2 + 2.0 * dx3 + dx4),
            y + w * (dy1 + 2.0 * dy2 + 2.0 * dy3 + dy4),
            wrap360(math.degrees(psi + w * (dp1 + 2.0 * dp2 + 2.0 * dp3 + r4))),
            u + w * (du1 + 2.0 * du2 + 2.0 * du3 + du4),
            v + w * (dv1 + 2.0 * dv2 + 2.0 * dv3 + dv4),
            r + w * (dr1 + 2.0 * dr2 + 2.0 * dr3 + dr4),
        )


@lru_cache(maxsize=64)
def dynamics(p: VehicleParams) -> Dynamics:
    """The stepper for one set of parameters (cached: ``VehicleParams`` is frozen)."""
    return Dynamics(p)


def rk4_step(
    p: VehicleParams,
    state: VehicleState,
    dt_s: float,
    wrench: tuple[float, float, float],
    current_en: tuple[float, float] = (0.0, 0.0),
    hold_surge_mps: float = math.nan,
) -> VehicleState:
    """Advance the state by ``dt_s`` with one classical Runge-Kutta step.

    The wrench (surge N, sway N, yaw N·m) and the water current (east, north,
    m/s) are held over the step. ``hold_surge_mps`` pins the surge speed and
    zeroes sway (the paper's kinematic mode, section 4.2); yaw stays dynamic.
    """
    s = state
    return VehicleState(
        *dynamics(p).step(
            s.x_m, s.y_m, s.heading_deg, s.surge_mps, s.sway_mps, s.yaw_rate_rps,
            dt_s, wrench[0], wrench[1], wrench[2], current_en[0], current_en[1], hold_surge_mps,
        )
    )  # fmt: skip


def integrate(
    p: VehicleParams,
    state: VehicleState,
    duration_s: float,
    max_step_s: float,
    wrench: tuple[float, float, float],
    current_en: tuple[float, float] = (0.0, 0.0),
    hold_surge_mps: float = math.nan,
) -> VehicleState:
    """Advance by ``duration_s`` in RK4 steps of at most ``max_step_s`` (a shorter last step)."""
    remaining = duration_s
    while remaining > 1e-12:
        h = max_step_s if remaining > max_step_s else remaining
        state = rk4_step(p, state, h, wrench, current_en, hold_surge_mps)
        remaining -= h
    return state
