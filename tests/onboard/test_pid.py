"""The heading PID (Eq. 22) and Table 4."""

from __future__ import annotations

import math

import pytest

from uuvlab.onboard import ControllerConfig, HeadingController, HeadingPid, PidConfig, ziegler_nichols


def test_table5_defaults() -> None:
    cfg = PidConfig()
    assert (cfg.kp, cfg.ki, cfg.kd) == (0.530, 0.400, 0.175)


def test_hand_computed_steps() -> None:
    pid = HeadingPid(PidConfig(integral_limit=100.0))
    s1 = pid.update(2.0, 0.1)
    assert (s1.p, s1.i, s1.d) == pytest.approx((1.06, 0.08, 0.0))  # no derivative on the first step
    s2 = pid.update(1.0, 0.1)
    assert (s2.p, s2.i, s2.d) == pytest.approx((0.53, 0.12, 0.175 * (1.0 - 2.0) / 0.1))
    assert s2.output == pytest.approx(s2.p + s2.i + s2.d)


def test_wrap_at_359_and_1_gives_2_degrees() -> None:
    ctl = HeadingController(ControllerConfig(initial_target_heading_deg=1.0))
    control, _ = ctl.on_heading(0, 359.0)
    assert control.error_deg == 2.0
    ctl = HeadingController(ControllerConfig(initial_target_heading_deg=359.0))
    control, _ = ctl.on_heading(0, 1.0)
    assert control.error_deg == -2.0


@pytest.mark.parametrize("dt", [0.0, -0.1, 0.6, math.nan])
def test_bad_dt_skips_integral_and_derivative(dt: float) -> None:
    pid = HeadingPid(PidConfig(max_dt_s=0.5))
    first = pid.update(4.0, 0.1)
    step = pid.update(-3.0, dt)
    assert step.i == first.i
    assert step.d == 0.0
    assert step.p == pytest.approx(0.53 * -3.0)
    # The step after resumes from the skipped step's error.
    after = pid.update(-3.0, 0.1)
    assert after.d == pytest.approx(0.0)


def test_anti_windup_holds_while_saturated_and_unwinds() -> None:
    pid = HeadingPid(PidConfig(integral_limit=100.0))
    pid.update(5.0, 0.1)
    held = pid.update(5.0, 0.1, saturated=True)
    assert held.i == pytest.approx(0.4 * 5.0 * 0.1)  # only the first step's integral
    unwinding = pid.update(-5.0, 0.1, saturated=True)
    assert unwinding.i == pytest.approx(0.0, abs=1e-15)


def test_own_output_limit_counts_as_saturation() -> None:
    pid = HeadingPid(PidConfig(output_limit_nm=1.0, integral_limit=100.0))
    a = pid.update(10.0, 0.1)
    assert a.output == 1.0
    b = pid.update(10.0, 0.1)
    assert b.i == a.i  # limited last step: no further wind-up


def test_integral_clamp() -> None:
    pid = HeadingPid(PidConfig(integral_limit=0.5))
    for _ in range(100):
        t = pid.update(10.0, 0.1)
    assert t.i == 0.5


def test_derivative_filter_smooths_a_step() -> None:
    raw = HeadingPid(PidConfig())
    filtered = HeadingPid(PidConfig(derivative_filter_hz=1.0))
    for pid in (raw, filtered):
        pid.update(0.0, 0.1)
    r, f = raw.update(1.0, 0.1), filtered.update(1.0, 0.1)
    rc = 1 / (2 * math.pi * 1.0)
    assert f.d == pytest.approx(r.d * 0.1 / (0.1 + rc))


def test_output_scale_scales_every_term() -> None:
    a, b = HeadingPid(PidConfig()), HeadingPid(PidConfig(output_scale=2.0))
    for e in (3.0, 1.0, -2.0):
        ta, tb = a.update(e, 0.1), b.update(e, 0.1)
    assert (tb.p, tb.i, tb.d) == pytest.approx((2 * ta.p, 2 * ta.i, 2 * ta.d))


def test_reset() -> None:
    pid = HeadingPid(PidConfig())
    pid.update(3.0, 0.1)
    pid.update(3.0, 0.1)
    pid.reset()
    assert pid.update(1.0, 0.1).d == 0.0


def test_ziegler_nichols_table4() -> None:
    g = ziegler_nichols(1.0, 2.0, "PID")
    assert (g.proportionality, g.integral_time_s, g.derivative_time_s) == pytest.approx((1.7, 1.0, 0.26))
    assert (g.kp, g.ki, g.kd) == pytest.approx((1 / 1.7, 1 / 1.7, 0.26 / 1.7))
    pi = ziegler_nichols(1.0, 2.0, "PI")
    assert (pi.kp, pi.ki, pi.kd) == pytest.approx((1 / 2.2, 1 / 2.2 / 1.7, 0.0))
    p = ziegler_nichols(0.5, 2.0, "P")
    assert (p.kp, p.ki, p.kd) == (1.0, 0.0, 0.0)


def test_table5_is_consistent_with_table4() -> None:
    # Table 5's gains are what Table 4 gives for delta_r ~ 1.11, T_r ~ 2.6 s.
    g = ziegler_nichols(1 / (1.7 * 0.530), 2.6, "PID")
    assert g.kp == pytest.approx(0.530)
    assert g.ki == pytest.approx(0.400, rel=0.03)
    assert g.kd == pytest.approx(0.175, rel=0.03)


def test_ziegler_nichols_rejects_nonsense() -> None:
    from uuvlab.onboard import ConfigError

    with pytest.raises(ConfigError, match="critical_period_s"):
        ziegler_nichols(1.0, 0.0)
    with pytest.raises(ConfigError, match="kind"):
        ziegler_nichols(1.0, 1.0, "PD")
