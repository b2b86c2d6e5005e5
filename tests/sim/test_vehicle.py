"""Physical sanity of the 3-DOF dynamics, against numbers worked out by hand."""

from __future__ import annotations

import math

import pytest

from uuvlab.onboard import AllocatorConfig, allocate_thrust, wrench
from uuvlab.sim.vehicle import VehicleParams, VehicleState, rk4_step

P = VehicleParams()
DT = 0.01


def run(state: VehicleState, seconds: float, w, current=(0.0, 0.0), hold=math.nan, dt=DT) -> VehicleState:
    for _ in range(int(round(seconds / dt))):
        state = rk4_step(P, state, dt, w, current, hold)
    return state


def kinetic_energy(s: VehicleState) -> float:
    return 0.5 * (P.m_x * s.surge_mps**2 + P.m_y * s.sway_mps**2 + P.m_psi * s.yaw_rate_rps**2)


def test_inertias_are_rigid_body_plus_added() -> None:
    assert P.m_x == pytest.approx(13.5 + 6.36)
    assert P.m_y == pytest.approx(13.5 + 7.12)
    assert P.m_psi == pytest.approx(0.37 + 0.22)  # not m - X_rdot (the paper's misprint)


def test_zero_thrust_decays_to_rest_and_never_gains_energy() -> None:
    s = VehicleState(0.0, 0.0, 30.0, 0.6, 0.3, 1.0)
    energy = kinetic_energy(s)
    for _ in range(60):
        s = run(s, 1.0, (0.0, 0.0, 0.0))
        e = kinetic_energy(s)
        # Coriolis terms do no work; damping only removes energy.
        assert e <= energy + 1e-12
        energy = e
    assert abs(s.surge_mps) < 0.01 and abs(s.sway_mps) < 0.01 and abs(s.yaw_rate_rps) < 0.01


def test_constant_surge_force_reaches_the_damping_terminal_speed() -> None:
    # 13.7 u + 141 u^2 = 30  ->  u = (-13.7 + sqrt(13.7^2 + 4*141*30)) / (2*141)
    expected = (-13.7 + math.sqrt(13.7**2 + 4 * 141 * 30)) / (2 * 141)
    assert expected == pytest.approx(0.41516, abs=1e-4)
    s = run(VehicleState(), 40.0, (30.0, 0.0, 0.0))
    assert s.surge_mps == pytest.approx(expected, abs=1e-6)
    assert s.sway_mps == pytest.approx(0.0, abs=1e-12) and s.yaw_rate_rps == pytest.approx(0.0, abs=1e-12)
    # Heading 0: all of it goes north.
    assert s.x_m == pytest.approx(0.0, abs=1e-9) and s.y_m > 10.0


def test_constant_yaw_moment_reaches_the_damping_yaw_rate() -> None:
    # N = N_r r + N_rr r|r| with N_r = 0, N_rr = 1.5:  r = sqrt(2 / 1.5) rad/s for N = 2 N·m
    s = run(VehicleState(), 20.0, (0.0, 0.0, 2.0))
    assert s.yaw_rate_rps == pytest.approx(math.sqrt(2.0 / 1.5), abs=1e-6)
    # A negative moment turns left just as fast.
    s = run(VehicleState(), 20.0, (0.0, 0.0, -2.0))
    assert s.yaw_rate_rps == pytest.approx(-math.sqrt(2.0 / 1.5), abs=1e-6)


def test_thrusters_through_b_give_the_expected_wrench_and_motion() -> None:
    cfg = AllocatorConfig()
    # Equal forward thrusts: Fx = 4 * 10 * cos 45, no sway, no yaw.
    fx, fy, n = wrench((10.0, 10.0, 10.0, 10.0), cfg)
    assert (fx, fy, n) == pytest.approx((40.0 * math.cos(math.radians(45)), 0.0, 0.0), abs=1e-12)
    # A pure yaw moment allocated and played back is the same moment: turns right.
    cmd = allocate_thrust(0.0, 0.0, 3.0, cfg)
    w = wrench(cmd.thrust_n, cfg)
    assert w == pytest.approx((0.0, 0.0, 3.0), abs=1e-9)
    s = run(VehicleState(heading_deg=10.0), 2.0, w)
    assert s.yaw_rate_rps > 0 and 10.0 < s.heading_deg < 180.0


def test_heading_east_moves_east_and_current_drifts_a_vehicle_at_rest() -> None:
    s = run(VehicleState(heading_deg=90.0, surge_mps=0.0), 10.0, (0.0, 0.0, 0.0), hold=1.0)
    assert (s.x_m, s.y_m) == pytest.approx((10.0, 0.0), abs=1e-9)
    # At rest relative to the water, a 0.1 m/s current carries the vehicle with it.
    s = run(VehicleState(heading_deg=0.0), 10.0, (0.0, 0.0, 0.0), current=(0.1, -0.05))
    assert (s.x_m, s.y_m) == pytest.approx((1.0, -0.5), abs=1e-9)
    assert s.surge_mps == 0.0 and s.sway_mps == 0.0


def test_turning_at_speed_couples_sway_through_coriolis() -> None:
    # Eq. 8: v_dot = -(M_x/M_y) u r + ...: a right turn at forward speed sways to port.
    s = VehicleState(surge_mps=0.5, yaw_rate_rps=0.5)
    s1 = rk4_step(P, s, 1e-4, (0.0, 0.0, 0.0))
    v_dot = s1.sway_mps / 1e-4
    assert v_dot == pytest.approx(-(P.m_x / P.m_y) * 0.5 * 0.5, rel=1e-3)


def test_halving_the_step_changes_the_result_very_little() -> None:
    w = (25.0, 0.0, 1.5)
    a = run(VehicleState(), 5.0, w, dt=0.01)
    b = run(VehicleState(), 5.0, w, dt=0.005)
    assert math.hypot(a.x_m - b.x_m, a.y_m - b.y_m) < 1e-6
