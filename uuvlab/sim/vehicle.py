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


def _derivative(
    p: VehicleParams,
    s: Vec6,
    wrench: tuple[float, float, float],
    current_en: tuple[float, float],
    hold_surge_mps: float,
) -> Vec6:
    """d/dt of (x, y, psi_rad, u, v, r); ``hold_surge_mps`` (not NaN) pins u and v (paper mode)."""
    _x, _y, psi, u, v, r = s
    fx, fy, n = wrench
    du, dv, dr = body_accelerations(p, u, v, r, fx, fy, n)
    if hold_surge_mps == hold_surge_mps:
        du = dv = 0.0
    c, sn = math.cos(psi), math.sin(psi)
    # Body (forward, starboard) to (east, north) for a compass heading psi.
    dx = u * sn + v * c + current_en[0]
    dy = u * c - v * sn + current_en[1]
    return (dx, dy, r, du, dv, dr)


def _along(s: Vec6, c: float, k: Vec6) -> Vec6:
    """``s + c * k``, element by element."""
    return (s[0] + c * k[0], s[1] + c * k[1], s[2] + c * k[2], s[3] + c * k[3], s[4] + c * k[4], s[5] + c * k[5])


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
    s0: Vec6 = (
        state.x_m,
        state.y_m,
        math.radians(state.heading_deg),
        state.surge_mps,
        state.sway_mps,
        state.yaw_rate_rps,
    )
    if hold_surge_mps == hold_surge_mps:
        s0 = (s0[0], s0[1], s0[2], hold_surge_mps, 0.0, s0[5])
    h = dt_s

    def f(s: Vec6) -> Vec6:
        return _derivative(p, s, wrench, current_en, hold_surge_mps)

    half = 0.5 * h
    k1 = f(s0)
    k2 = f(_along(s0, half, k1))
    k3 = f(_along(s0, half, k2))
    k4 = f(_along(s0, h, k3))
    s1 = tuple(a + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4) for a, b1, b2, b3, b4 in zip(s0, k1, k2, k3, k4))
    return VehicleState(s1[0], s1[1], wrap360(math.degrees(s1[2])), s1[3], s1[4], s1[5])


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
