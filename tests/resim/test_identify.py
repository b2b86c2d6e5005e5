"""Yaw model identification (issue 13): checked against the scenario's own vehicle parameters
(the independent truth the simulator integrated) and against series integrated here."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from uuvlab.logs import empty_table, open_log
from uuvlab.logs.model import MissionLog
from uuvlab.logs.writers import write_log
from uuvlab.resim.identify import (
    Estimate,
    IdentificationError,
    YawModel,
    damping_moment_nm,
    draw_parameters,
    identify_yaw,
    series_from_moments,
    unwrap_heading_rad,
)
from uuvlab.resim.yawfit import cut_segments, fit_output_error, interval_fit
from uuvlab.sim import get_scenario, simulate

ROOT = Path(__file__).resolve().parents[2] / "datasets"
Models = dict[str, tuple[MissionLog, YawModel]]


def truth(log: MissionLog) -> tuple[float, float, float]:
    """(M_psi, N_r, N_r|r|) of the scenario the log was simulated from."""
    v = json.loads(log.config_json or "{}")["scenario"]["vehicle"]
    return v["yaw_inertia_kgm2"] + v["added_inertia_yaw_kgm2"], v["linear_damping_yaw"], v["quadratic_damping_yaw"]


def curve_error(model: YawModel, nr: float, nrr: float) -> float:
    """Largest error of the damping curve over |r| <= the run's 99th-percentile rate, relative to its top."""
    r = np.linspace(-1.0, 1.0, 401) * math.radians(model.fit.yaw_rate_p99_dps)
    true = nr * r + nrr * np.abs(r) * r
    return float(np.max(np.abs(damping_moment_nm(model, r) - true)) / np.max(np.abs(true)))


# --- the interval relation on a series integrated here ----------------------------------------


def integrate_series(
    m: float, nr: float, nrr: float, d: float, *, h: float = 0.05, latency: float = 0.003, n: int = 400
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Compass times, headings (deg, wrapped), command times and moments of a held-moment yaw run.

    A moment is commanded at each reading (a pseudo-random PID-like law of the heading) and acts
    from ``latency`` after it until the next command; the yaw row is integrated with 1e-4 s Euler
    steps, independently of uuvlab's RK4.
    """
    rng = np.random.default_rng(7)
    t = np.arange(n + 1) * h
    psi, r, cmd = 0.3, 0.0, 0.0
    heads, moments = [], []
    dt = 1e-4
    for k in range(n + 1):
        heads.append(math.degrees(psi) % 360.0)
        new = -4.0 * (psi - 0.5 * math.sin(0.7 * t[k])) - 1.0 * r + 2.0 * rng.standard_normal()
        moments.append(new)
        for j in range(int(round(h / dt))):
            held = cmd if j * dt < latency else new
            r += dt * (held + d - nr * r - nrr * abs(r) * r) / m
            psi += dt * r
        cmd = new
    return t, np.array(heads), t + latency, np.array(moments)


def test_interval_regression_recovers_the_yaw_row_of_a_held_moment_series() -> None:
    t, heads, apply, moments = integrate_series(0.59, 0.4, 1.5, 0.2)
    series = series_from_moments(t, heads, apply, moments)
    m, nr, nrr, d = interval_fit(series)
    assert m == pytest.approx(0.59, rel=0.01)
    rates = np.diff(series.psi_rad) / np.diff(t)
    span = np.linspace(-1.0, 1.0, 201) * np.max(np.abs(rates))
    true = 0.4 * span + 1.5 * np.abs(span) * span
    # The interval relation takes the damping at one rate per interval: a few per cent on the curve.
    assert np.max(np.abs(nr * span + nrr * np.abs(span) * span - true)) < 0.06 * np.max(np.abs(true))
    assert d == pytest.approx(0.2, abs=0.02)


def test_the_output_error_fit_of_a_held_moment_series_is_exact() -> None:
    t, heads, apply, moments = integrate_series(0.59, 0.4, 1.5, 0.2)
    series = series_from_moments(t, heads, apply, moments)
    fit = fit_output_error(cut_segments(series, 20), interval_fit(series), local_dist=False)
    m, nr, nrr, d = fit.theta
    assert m == pytest.approx(0.59, rel=0.002)
    assert nr == pytest.approx(0.4, abs=0.01)
    assert nrr == pytest.approx(1.5, rel=0.01)
    assert d == pytest.approx(0.2, abs=0.002)


def test_a_central_difference_against_one_command_is_the_trap_the_interval_form_avoids() -> None:
    t, heads, apply, moments = integrate_series(0.59, 0.0, 1.5, 0.0)
    psi = unwrap_heading_rad(heads)
    h = 0.05
    rate = (psi[2:] - psi[:-2]) / (2 * h)
    accel = (psi[2:] - 2 * psi[1:-1] + psi[:-2]) / h**2
    x = np.column_stack([moments[1:-1], -rate, -np.abs(rate) * rate, np.ones_like(rate)])
    c, *_ = np.linalg.lstsq(x, accel, rcond=None)
    naive_m, naive_nr = 1 / c[0], c[1] / c[0]
    m, nr, _nrr, _d = interval_fit(series_from_moments(t, heads, apply, moments))
    assert abs(naive_m - 0.59) / 0.59 > 0.2 or abs(naive_nr) > 1.0  # the trap: one command per difference
    assert m == pytest.approx(0.59, rel=0.01)
    assert abs(nr) < 0.05


def test_heading_is_unwrapped_the_short_way_round_across_north() -> None:
    psi = np.degrees(unwrap_heading_rad(np.array([358.0, 359.5, 1.0, 2.5, 1.0, 359.0])))
    assert psi == pytest.approx([358.0, 359.5, 361.0, 362.5, 361.0, 359.0])


def test_the_moment_held_over_each_interval_switches_when_the_command_was_published() -> None:
    t = np.array([0.0, 0.05, 0.10, 0.15])
    s = series_from_moments(t, np.zeros(4), t + 0.003, np.array([1.0, 2.0, 3.0, 4.0]))
    assert list(s.n_after_nm) == [1.0, 2.0, 3.0]
    assert list(s.n_before_nm[1:]) == [1.0, 2.0]
    assert s.switch_s == pytest.approx([0.003, 0.003, 0.003])
    # Nothing was commanded before the first reading: its first 3 ms are unknown, so it is not used.
    assert list(s.usable) == [False, True, True]


# --- simulator logs: the scenario's parameters are the truth --------------------------------------


@pytest.fixture(scope="module")
def pool_models() -> Models:
    out = {}
    for name in ("01-case1-left.bag", "02-case2-right", "05-calm.bag", "13-bend.mcap"):
        log = open_log(ROOT / "pool-campaign" / name)
        out[name] = (log, identify_yaw(log))
    return out


@pytest.mark.parametrize("name", ["case-1.bag", "case-2.mcap", "case-3"])
def test_paper_logs_give_the_scenario_yaw_row(name: str) -> None:
    log = open_log(ROOT / "paper" / name)
    model = identify_yaw(log)
    m, nr, nrr = truth(log)
    assert model.yaw_inertia_kgm2.value == pytest.approx(m, rel=0.05)
    assert curve_error(model, nr, nrr) < 0.15
    assert model.fit.r_squared > 0.95
    assert model.compass_delay_s.value < 0.005  # the simulator's compass has no delay


def test_pool_logs_give_m_psi_within_5_percent_with_an_interval_around_it(pool_models: Models) -> None:
    for name, (log, model) in pool_models.items():
        m, _nr, _nrr = truth(log)
        est = model.yaw_inertia_kgm2
        assert est.value == pytest.approx(m, rel=0.05), name
        assert est.ci95_lo < est.value < est.ci95_hi, name
        assert est.ci95_lo - 0.01 * m <= m <= est.ci95_hi + 0.01 * m, name


def test_pool_logs_estimate_compass_noise_and_gusts(pool_models: Models) -> None:
    log, model = pool_models["01-case1-left.bag"]
    sc = json.loads(log.config_json or "{}")["scenario"]
    assert model.fit.heading_residual_std_deg == pytest.approx(sc["compass"]["noise_std_deg"], rel=0.15)
    assert model.disturbance_std_nm == pytest.approx(sc["gust_std_nm"], rel=0.25)
    calm = pool_models["05-calm.bag"][1]
    assert calm.fit.heading_residual_std_deg < 0.01 and calm.disturbance_std_nm < 0.02
    assert curve_error(calm, 0.0, 1.5) < 0.15


def test_model_to_dict_has_every_estimate_with_its_interval(pool_models: Models) -> None:
    model = pool_models["01-case1-left.bag"][1]
    data = json.loads(json.dumps(model.to_dict()))
    for key in ("yaw_inertia_kgm2", "yaw_damping_linear", "yaw_damping_quadratic", "disturbance_moment_nm"):
        lo, hi = data[key]["ci95"]
        assert lo <= data[key]["value"] <= hi
    assert data["fit"]["intervals_used"] > 1000
    assert "prediction error" in data["method"]
    assert data["moment_source"].startswith("thrusts through Eq. 10")


def test_damping_moment_curve_is_linear_plus_quadratic() -> None:
    model = identify_yaw(open_log(ROOT / "paper" / "case-2.mcap"), compass_delay_s=0.0)
    assert model.compass_delay_s == Estimate(0.0, 0.0, 0.0)  # stated, not fitted
    nr, nrr = model.yaw_damping_linear.value, model.yaw_damping_quadratic.value
    assert damping_moment_nm(model, -0.5) == pytest.approx(-(0.5 * nr + 0.25 * nrr))
    assert damping_moment_nm(model, [0.0, 1.0]) == pytest.approx([0.0, nr + nrr])


def test_a_log_without_compass_or_moment_is_refused_by_name() -> None:
    log = open_log(ROOT / "paper" / "case-1.bag")
    with pytest.raises(IdentificationError, match=r"case-1\.bag: cannot identify the yaw model: too few compass"):
        identify_yaw(log.with_tables(heading=empty_table("heading")))
    silent = log.with_tables(thrusters=empty_table("thrusters"), control=empty_table("control"))
    with pytest.raises(IdentificationError, match=r"case-1\.bag: .*no yaw moment") as err:
        identify_yaw(silent)
    assert isinstance(err.value, ValueError)


def test_the_control_moment_is_used_when_no_thrusts_were_recorded() -> None:
    log = open_log(ROOT / "paper" / "case-3")
    model = identify_yaw(log.with_tables(thrusters=empty_table("thrusters")), compass_delay_s=0.0)
    assert model.moment_source == "/heading/control yaw_moment_nm"
    assert model.yaw_inertia_kgm2.value == pytest.approx(truth(log)[0], rel=0.05)


@pytest.mark.slow
@pytest.mark.parametrize(("scenario", "seed", "duration_s"), [("pool-case-2", 42, 180.0), ("pool-long", None, None)])
def test_minutes_of_pool_running_give_the_damping_curve_within_15_percent(
    scenario: str, seed: int | None, duration_s: float | None, tmp_path: Path
) -> None:
    # The excitation the curve needs (docs/identification.md): the 60 s pool runs pin M_psi down but
    # leave the curve 1-45 % off; three minutes of the same closed-loop running bring it within 15 %,
    # and the scenario made for it (pool-long, five minutes) does as it is.
    run = simulate(get_scenario(scenario), seed=seed, duration_s=duration_s)
    log = open_log(write_log(run.records, tmp_path / "p.mcap", "mcap"))
    model = identify_yaw(log)
    m, nr, nrr = truth(log)
    assert model.yaw_inertia_kgm2.value == pytest.approx(m, rel=0.05)
    assert curve_error(model, nr, nrr) < 0.15
    assert model.fit.yaw_rate_p99_dps > 30.0  # the rates the curve is compared over


def test_a_real_log_that_barely_turned_says_the_model_cannot_be_trusted() -> None:
    # tests/data/ardusub/small.BIN: a real ArduSub log (provenance in its README); the vehicle turned < 1 deg/s.
    log = open_log(Path(__file__).resolve().parents[1] / "data" / "ardusub" / "small.BIN")
    model = identify_yaw(log)
    text = " ".join(model.warnings)
    assert "M_psi is poorly determined" in text and "the damping is not identifiable" in text
    assert model.to_dict()["warnings"] == list(model.warnings)
    assert identify_yaw(open_log(ROOT / "pool-campaign" / "05-calm.bag")).warnings == ()


def test_parameters_are_drawn_jointly_from_the_models_covariance(pool_models: Models) -> None:
    model = pool_models["01-case1-left.bag"][1]
    cov = np.array(model.covariance)
    assert cov.shape == (4, 4) and np.allclose(cov, cov.T)
    half = model.yaw_inertia_kgm2.ci95_hi - model.yaw_inertia_kgm2.value
    assert math.sqrt(cov[0, 0]) * 1.959963984540054 == pytest.approx(half)
    rng = np.random.default_rng(3)
    draws = np.array([draw_parameters(model, rng) for _ in range(400)])
    assert np.all(draws[:, 0] > 0)
    r = np.linspace(0.0, math.radians(model.fit.yaw_rate_p99_dps), 20)
    assert np.all(draws[:, 1:2] * r + draws[:, 2:3] * r * r >= 0)
    assert np.mean(draws[:, 0]) == pytest.approx(model.yaw_inertia_kgm2.value, abs=3 * half / 1.96 / 20)
    # N_r and N_r|r| trade off against each other: drawn independently they would spread the curve.
    assert cov[1, 2] < 0 and np.corrcoef(draws[:, 1], draws[:, 2])[0, 1] < -0.5
