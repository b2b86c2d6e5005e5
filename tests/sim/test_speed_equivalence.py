"""The fast scalar RK4 against Eq. 8 integrated the plain way, written out here independently."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from uuvlab.sim.runner import ClosedLoop
from uuvlab.sim.scenarios import get_scenario
from uuvlab.sim.vehicle import VehicleParams, VehicleState, dynamics, rk4_step

P = VehicleParams()
REL = 1e-9
Inputs = Callable[[int], tuple[tuple[float, float, float], tuple[float, float]]]


def eq8(s: np.ndarray, wrench: tuple[float, float, float], current: tuple[float, float], pinned: bool) -> np.ndarray:
    """d/dt (x, y, psi, u, v, r) straight from Eq. 8 (heading in radians, never wrapped)."""
    _x, _y, psi, u, v, r = s
    fx, fy, n = wrench
    mx = P.mass_kg + P.added_mass_surge_kg
    my = P.mass_kg + P.added_mass_sway_kg
    mpsi = P.yaw_inertia_kgm2 + P.added_inertia_yaw_kgm2
    du = (fx + my * v * r - (P.linear_damping_surge + P.quadratic_damping_surge * abs(u)) * u) / mx
    dv = (fy - mx * u * r - (P.linear_damping_sway + P.quadratic_damping_sway * abs(v)) * v) / my
    dr = (n + (mx - my) * u * v - (P.linear_damping_yaw + P.quadratic_damping_yaw * abs(r)) * r) / mpsi
    if pinned:
        du = dv = 0.0
    # Body (forward, starboard) to (east, north) for a compass heading, plus the water's own motion.
    east = u * math.sin(psi) + v * math.cos(psi) + current[0]
    north = u * math.cos(psi) - v * math.sin(psi) + current[1]
    return np.array([east, north, r, du, dv, dr])


def reference(s0: np.ndarray, steps: int, h: float, inputs: Inputs, pinned: bool = False) -> np.ndarray:
    """Classical RK4 on a numpy state vector; ``inputs(k)`` gives (wrench, current) of step k."""
    s = s0.copy()
    out = [s.copy()]
    for k in range(steps):
        w, c = inputs(k)
        k1 = eq8(s, w, c, pinned)
        k2 = eq8(s + 0.5 * h * k1, w, c, pinned)
        k3 = eq8(s + 0.5 * h * k2, w, c, pinned)
        k4 = eq8(s + h * k3, w, c, pinned)
        s = s + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(s.copy())
    return np.array(out)


def inputs(k: int) -> tuple[tuple[float, float, float], tuple[float, float]]:
    """Thrust that changes sign, a yaw moment that turns the vehicle through north, a turning current."""
    t = 0.01 * k
    wrench = (12.0 * math.cos(0.7 * t), 3.0 * math.sin(1.3 * t), 0.8 * math.sin(0.9 * t) + 0.1)
    current = (0.05 * math.cos(0.2 * t), -0.03 + 0.02 * math.sin(0.5 * t))
    return wrench, current


def as_vector(s: VehicleState) -> np.ndarray:
    return np.array([s.x_m, s.y_m, math.radians(s.heading_deg), s.surge_mps, s.sway_mps, s.yaw_rate_rps])


def assert_close(fast: list[VehicleState], ref: np.ndarray) -> None:
    for state, want in zip(fast, ref, strict=True):
        got = as_vector(state)
        # The fast path wraps the heading to [0, 360); compare the wrapped difference.
        got[2] = want[2] + math.remainder(got[2] - want[2], 2.0 * math.pi)
        scale = np.maximum(np.abs(want), 1.0)
        assert np.all(np.abs(got - want) <= REL * scale), (got, want)


@pytest.mark.parametrize("pinned", [False, True])
def test_rk4_step_matches_a_plain_rk4_of_eq8(pinned: bool) -> None:
    start = VehicleState(2.0, -1.0, 350.0, 0.4, -0.05, 0.2)
    hold = 0.5 if pinned else math.nan
    steps, h = 400, 0.01
    fast = [start]
    for k in range(steps):
        w, c = inputs(k)
        fast.append(rk4_step(P, fast[-1], h, w, c, hold))
    s0 = as_vector(start)
    if pinned:
        s0[3], s0[4] = 0.5, 0.0
    ref = reference(s0, steps, h, inputs, pinned)
    # The heading must really cross north (the wrap) and turn, or the test shows little.
    headings = [s.heading_deg for s in fast]
    assert min(headings) < 10.0 and max(headings) > 350.0
    assert_close(fast[1:], ref[1:])


def test_step_is_the_same_floats_as_rk4_step() -> None:
    s = VehicleState(1.0, 2.0, 10.0, 0.3, 0.02, -0.1)
    got = dynamics(P).step(1.0, 2.0, 10.0, 0.3, 0.02, -0.1, 0.007, 5.0, -1.0, 0.3, 0.01, 0.02, math.nan)
    assert got == tuple(vars(rk4_step(P, s, 0.007, (5.0, -1.0, 0.3), (0.01, 0.02))).values())


def test_closed_loop_advance_steps_on_the_grid_with_gusts_and_current() -> None:
    """The loop's float-carrying advance equals rk4_step per grid cell (cut at the stop time)."""
    sc = get_scenario("pool-cross-current").with_options(duration_s=10.0)
    loop, twin = ClosedLoop(sc), ClosedLoop(sc)
    loop.wrench = twin.wrench = (8.0, 0.5, 0.4)
    end_ns = 3 * loop.step_ns + loop.step_ns // 3  # a short last step
    loop.advance(end_ns)
    state, now = twin.state, 0
    while now < end_ns:
        cell = now // twin.step_ns
        stop = min(end_ns, (cell + 1) * twin.step_ns)
        w = (8.0, 0.5, 0.4 + twin.gusts.at(cell))
        twin.now_ns = now
        twin.state = state
        state = rk4_step(sc.vehicle, state, (stop - now) / 1e9, w, twin.current_en(), twin.hold)
        now = stop
    assert loop.now_ns == end_ns
    assert loop.state == state
