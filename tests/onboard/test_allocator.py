"""Heading-priority allocation against Eq. 9 written out by hand."""

from __future__ import annotations

import math

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from uuvlab.onboard import AllocatorConfig, allocate_thrust, b_matrix, pseudo_inverse


def eq9(t, cfg: AllocatorConfig):
    """Eq. 9, literally: (Fx, Fy, N) of thrusts T1..T4."""
    a = math.radians(cfg.thruster_angle_deg)
    r = cfg.moment_arm_m
    t1, t2, t3, t4 = t
    fx = (t1 + t2 + t3 + t4) * math.cos(a)
    fy = (t1 - t2 + t3 - t4) * math.sin(a)
    n = t1 * r - t2 * r - t3 * r + t4 * r
    return fx, fy, n


CFG = AllocatorConfig()
wrenches = st.tuples(st.floats(-150, 150), st.floats(-150, 150), st.floats(-50, 50))


def test_defaults_are_the_papers() -> None:
    assert (CFG.thruster_angle_deg, CFG.moment_arm_m, CFG.max_thrust_n, CFG.reduction_k, CFG.mode) == (
        45.0,
        0.19,
        45.0,
        0.5,
        "paper",
    )
    assert CFG.max_yaw_moment_nm == pytest.approx(4 * 0.19 * 45)


def test_pseudo_inverse_is_a_right_inverse() -> None:
    b = b_matrix(CFG)
    pinv = pseudo_inverse(b)
    for i in range(3):
        for j in range(3):
            bij = sum(b[i][k] * pinv[k][j] for k in range(4))
            assert bij == pytest.approx(1.0 if i == j else 0.0, abs=1e-12)
    # Closed form for the symmetric layout: T1 = Fx/4c + Fy/4s + N/4r.
    c = math.cos(math.radians(45.0))
    assert pinv[0] == pytest.approx([1 / (4 * c), 1 / (4 * c), 1 / (4 * 0.19)])


@settings(max_examples=2000, deadline=None)
@given(w=st.tuples(st.floats(-40, 40), st.floats(-40, 40), st.floats(-10, 10)))
def test_unsaturated_reproduces_the_wrench(w) -> None:
    cmd = allocate_thrust(*w, CFG)
    if cmd.saturated:
        return  # covered below
    assert cmd.scale == 1.0
    assert eq9(cmd.thrust_n, CFG) == pytest.approx(w, abs=1e-9)


@pytest.mark.parametrize("mode", ["paper", "exact"])
@settings(max_examples=1500, deadline=None)
@given(w=wrenches)
# Found by a CI run: yaw alone shrunk to the limit used to leave 45.00000000000001 N.
@example(w=(0.0, 1.0, 49.41294191767949))
def test_saturated_fits_and_keeps_yaw(mode: str, w) -> None:
    cfg = AllocatorConfig(mode=mode)
    fx, fy, n = w
    cmd = allocate_thrust(fx, fy, n, cfg)
    assert all(abs(t) <= cfg.max_thrust_n for t in cmd.thrust_n)
    gx, gy, gn = eq9(cmd.thrust_n, cfg)
    if abs(n) <= cfg.max_yaw_moment_nm:
        assert not cmd.yaw_saturated
        assert gn == pytest.approx(n, abs=1e-9)  # heading priority: N kept
    else:
        assert cmd.yaw_saturated and cmd.saturated
        assert gn == pytest.approx(math.copysign(cfg.max_yaw_moment_nm, n), abs=1e-9)
    # Surge and sway are scaled together, never rotated.
    assert (gx, gy) == pytest.approx((cmd.scale * fx, cmd.scale * fy), abs=1e-9)
    if cmd.scale < 1.0:
        assert cmd.saturated
    if mode == "paper" and cmd.scale > 0:
        n_halvings = math.log(cmd.scale) / math.log(cfg.reduction_k)
        assert n_halvings == pytest.approx(round(n_halvings), abs=1e-9)


@settings(max_examples=1500, deadline=None)
@given(w=wrenches)
def test_exact_scale_is_the_largest_that_fits_and_never_below_paper(w) -> None:
    exact = allocate_thrust(*w, AllocatorConfig(mode="exact"))
    paper = allocate_thrust(*w, AllocatorConfig(mode="paper"))
    assert exact.scale >= paper.scale
    if exact.scale < 1.0 and not exact.yaw_saturated:
        # A hair more surge/sway would not fit.
        fx, fy, n = w
        pinv = pseudo_inverse(b_matrix(CFG))
        bigger = exact.scale * (1 + 1e-9) + 1e-12
        t = [bigger * (row[0] * fx + row[1] * fy) + row[2] * n for row in pinv]
        assert max(abs(v) for v in t) > CFG.max_thrust_n


def test_worked_example() -> None:
    # Surge 100 N with 20 N·m yaw: T = 100/(4c) +- 20/(4r) = 35.355 +- 26.316 -> 61.67 > 45.
    cmd = allocate_thrust(100.0, 0.0, 20.0, CFG)
    assert cmd.saturated and not cmd.yaw_saturated
    assert cmd.scale == 0.5  # one halving: 17.68 + 26.32 = 44.0 <= 45
    exact = allocate_thrust(100.0, 0.0, 20.0, AllocatorConfig(mode="exact"))
    c = math.cos(math.radians(45))
    assert exact.scale == pytest.approx((45 - 20 / 0.76) / (100 / (4 * c)), rel=1e-12)
    assert max(exact.thrust_n) == pytest.approx(45.0, abs=1e-9)
