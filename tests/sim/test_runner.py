"""The closed loop: paper mode, timing and ordering, determinism, disturbances."""

from __future__ import annotations

import json
import operator
from dataclasses import replace

import numpy as np
import pytest

from uuvlab.onboard import ControllerConfig, HeadingController, __version__, wrap180
from uuvlab.onboard.topics import (
    COMPASS_TOPIC,
    CONFIG_TOPIC,
    CONTROL_TOPIC,
    GROUND_TRUTH_TOPIC,
    PLAN_TOPIC,
    SONAR_TOPICS,
    TARGET_TOPIC,
    THRUSTER_TOPIC,
)
from uuvlab.sim import SCENARIOS, ScenarioError, get_scenario, simulate

NS = 1_000_000_000


def series(run, topic: str, attr: str) -> tuple[np.ndarray, np.ndarray]:
    msgs = [r.message for r in run.topic(topic)]
    t0 = run.scenario.start_time_ns
    return (np.array([(m.stamp_ns - t0) / NS for m in msgs]), np.array([getattr(m, attr) for m in msgs]))


def replay_in_record_order(run) -> tuple[list, list]:
    """Feed the recorded inputs, in record order, to a fresh controller."""
    ctl = HeadingController(run.config)
    plans, controls = [], []
    for r in run.records:
        m = r.message
        if r.topic == TARGET_TOPIC:
            ctl.on_target(m.stamp_ns, m.heading_deg)
        elif r.topic == COMPASS_TOPIC:
            out = ctl.on_heading(m.stamp_ns, m.heading_deg)
            if out is not None:
                controls.append(out[0])
        elif r.topic in SONAR_TOPICS.values():
            plan = ctl.on_range(m.stamp_ns, m.probe, m.range_m, m.min_range_m, m.max_range_m)
            if plan is not None:
                plans.append(plan)
    return plans, controls


@pytest.mark.parametrize("name", ["paper-case-1", "paper-case-2", "paper-case-3"])
def test_paper_mode_reaches_the_axis_and_stays_within_10_cm(name: str) -> None:
    run = simulate(get_scenario(name))
    t, lateral = series(run, GROUND_TRUTH_TOPIC, "lateral_offset_m")
    _, heading = series(run, GROUND_TRUTH_TOPIC, "heading_deg")
    _, surge = series(run, GROUND_TRUTH_TOPIC, "surge_mps")
    assert np.all(surge == 1.0)  # section 4.2: constant forward speed
    reached = np.flatnonzero(np.abs(lateral) <= 0.05)
    assert reached.size and t[reached[0]] < 30.0, "never reached the axis"
    assert np.abs(lateral[reached[0] :]).max() <= 0.1
    target = run.scenario.target_heading_deg
    err = np.array([wrap180(h - target) for h in heading])
    assert np.abs(err[t >= 40.0]).max() < 1.0  # the heading settles on the target
    # The start really was where the case says.
    assert lateral[0] == pytest.approx(run.scenario.start_offset_m)


def test_the_three_paper_cases_start_on_their_sides() -> None:
    lat = {n: SCENARIOS[n].start_offset_m for n in ("paper-case-1", "paper-case-2", "paper-case-3")}
    assert lat["paper-case-1"] == pytest.approx(-1.0) and lat["paper-case-2"] == pytest.approx(1.0)
    assert abs(lat["paper-case-3"]) <= 0.2
    case1 = SCENARIOS["paper-case-1"]
    assert wrap180(case1.initial_heading_deg - case1.target_heading_deg) < 0  # heading left of the target


def test_same_seed_same_records_other_seed_other_records() -> None:
    sc = get_scenario("pool-case-2")
    a = simulate(sc, duration_s=8.0)
    b = simulate(sc, duration_s=8.0)
    c = simulate(sc, duration_s=8.0, seed=99)
    # repr compares NaN fields as equal text, where == on dataclasses would not.
    assert [repr(r) for r in a.records] == [repr(r) for r in b.records]
    assert [repr(r) for r in a.records] != [repr(r) for r in c.records]


def test_records_are_in_consumption_order_and_replay_exactly_without_jitter() -> None:
    run = simulate(get_scenario("pool-case-3"), duration_s=20.0)
    log_times = [r.log_time_ns for r in run.records]
    assert log_times == sorted(log_times)
    plans, controls = replay_in_record_order(run)
    assert repr(plans) == repr([r.message for r in run.topic(PLAN_TOPIC)])
    assert repr(controls) == repr([r.message for r in run.topic(CONTROL_TOPIC)])


def test_recorder_jitter_breaks_log_order_replay_but_not_the_links() -> None:
    run = simulate(get_scenario("pool-recorder-jitter"), duration_s=20.0)
    log_times = [r.log_time_ns for r in run.records]
    assert log_times == sorted(log_times)
    plans, controls = replay_in_record_order(run)
    recorded = [r.message for r in run.topic(CONTROL_TOPIC)]
    key = operator.attrgetter("stamp_ns")
    assert repr(sorted(controls, key=key)) != repr(sorted(recorded, key=key))
    # The links still name real inputs: every plan's heading stamp is a compass stamp.
    compass_stamps = {r.message.stamp_ns for r in run.topic(COMPASS_TOPIC)}
    assert all(r.message.heading_stamp_ns in compass_stamps for r in run.topic(PLAN_TOPIC)[5:])
    # Somewhere the recorder stored a sonar reading before a compass reading stamped earlier.
    order = [(r.topic, r.message.stamp_ns) for r in run.records if r.topic == COMPASS_TOPIC or "/sonar/" in r.topic]
    assert any(a[1] > b[1] for a, b in zip(order, order[1:]))


def test_stamps_latencies_and_links() -> None:
    sc = get_scenario("pool-case-1")
    run = simulate(sc, duration_s=5.0)
    transport = round(sc.transport_latency_s * NS)
    compute = round(sc.compute_latency_s * NS)
    for r in run.topic(COMPASS_TOPIC) + [r for t in SONAR_TOPICS.values() for r in run.topic(t)]:
        assert r.log_time_ns - r.message.stamp_ns == transport
    controls = run.topic(CONTROL_TOPIC)
    thrusts = run.topic(THRUSTER_TOPIC)
    compass = {r.message.stamp_ns: r for r in run.topic(COMPASS_TOPIC)}
    assert len(controls) == len(thrusts) == len(compass)
    for c, th in zip(controls, thrusts):
        assert c.message.stamp_ns == th.message.stamp_ns
        assert c.log_time_ns == compass[c.message.stamp_ns].log_time_ns + compute
    # Probes fire in sequence: four distinct stamps within one 0.1 s frame.
    for plan in [r.message for r in run.topic(PLAN_TOPIC)][3:]:
        stamps = plan.range_stamps_ns
        assert len(set(stamps)) == 4 and max(stamps) - min(stamps) < 0.1 * NS
        assert plan.stamp_ns == max(stamps)


def test_config_and_target_are_latched_at_the_start() -> None:
    run = simulate(get_scenario("pool-paper-rule"), duration_s=2.0)
    first = run.records[0]
    assert first.topic == CONFIG_TOPIC
    data = json.loads(first.message.json)
    assert data["software_version"] == __version__
    assert ControllerConfig.from_dict(data["controller"]) == run.config
    assert run.config.planner.rule == "paper" and run.config.pid == ControllerConfig().pid  # Table 5 untouched
    assert data["scenario"]["name"] == "pool-paper-rule"
    targets = run.topic(TARGET_TOPIC)
    assert len(targets) == 1 and targets[0].message.heading_deg == pytest.approx(15.0)
    assert targets[0].log_time_ns == run.scenario.start_time_ns


@pytest.mark.parametrize("rate", [10.0, 20.0, 50.0])
def test_compass_rate_is_a_parameter(rate: float) -> None:
    run = simulate(replace(get_scenario("pool-calm"), compass_rate_hz=rate), duration_s=4.0)
    t, _ = series(run, COMPASS_TOPIC, "heading_deg")
    assert len(t) == int(4.0 * rate) + 1
    assert np.diff(t) == pytest.approx(1.0 / rate)
    assert len(run.topic(GROUND_TRUTH_TOPIC)) == len(t)


def test_table5_limit_cycles_at_10_hz_and_is_calm_at_20_hz() -> None:
    calm = get_scenario("pool-calm")
    std = {}
    for rate in (10.0, 20.0):
        run = simulate(replace(calm, compass_rate_hz=rate), duration_s=40.0)
        t, rr = series(run, GROUND_TRUTH_TOPIC, "yaw_rate_dps")
        std[rate] = rr[t >= 20.0].std()
    assert std[20.0] < 1.0  # settled: the yaw rate is all but still
    assert std[10.0] > 20.0  # a sustained oscillation


def test_dead_probe_and_dropout_burst() -> None:
    dead = simulate(get_scenario("pool-dead-probe"), duration_s=10.0)
    assert not dead.topic(SONAR_TOPICS["stern_left"])
    statuses = {r.message.status for r in dead.topic(PLAN_TOPIC)[10:]}
    assert statuses == {"ONE_SIDE"}
    burst = simulate(get_scenario("pool-dropout-burst"), duration_s=30.0)
    t0 = burst.scenario.start_time_ns
    sonar_t = np.array([(r.message.stamp_ns - t0) / NS for r in burst.records if "/sonar/" in r.topic])
    assert not np.any((sonar_t >= 20.0) & (sonar_t < 26.0))
    assert np.any(sonar_t >= 26.0) and np.any(sonar_t < 20.0)


def test_compass_bias_and_uncompensated_temperature_show_in_the_readings() -> None:
    run = simulate(get_scenario("pool-compass-bias"), duration_s=10.0)
    _, measured = series(run, COMPASS_TOPIC, "heading_deg")
    _, true = series(run, GROUND_TRUTH_TOPIC, "heading_deg")
    assert np.mean([wrap180(m - t) for m, t in zip(measured, true)]) == pytest.approx(2.0, abs=0.1)
    sc = get_scenario("pool-uncompensated-temperature")
    still = replace(
        sc,
        initial_heading_deg=sc.target_heading_deg,
        start_offset_m=0.0,
        gust_std_nm=0.0,
        current_cross_mps=0.0,
        current_variation_mps=0.0,
    )
    run = simulate(still, duration_s=3.0)
    # Across the 6.5 m pool a right plus a left probe see 2 (R - face offset) / cos(dev), scaled.
    plans = [r.message for r in run.topic(PLAN_TOPIC)][2:]
    widths = [(p.ranges_m[0] + p.ranges_m[2]) for p in plans]
    expected = 2 * (3.25 - 0.17) * sc.sonar.range_scale
    assert np.mean(widths) == pytest.approx(expected, abs=0.01)
    assert expected > 2 * (3.25 - 0.17) + 0.15


def test_bend_target_follows_the_axis() -> None:
    run = simulate(get_scenario("tunnel-bend"))
    targets = [r.message.heading_deg for r in run.topic(TARGET_TOPIC)]
    assert targets[0] == pytest.approx(0.0) and targets[-1] == pytest.approx(30.0)
    t, lateral = series(run, GROUND_TRUTH_TOPIC, "lateral_offset_m")
    _, station = series(run, GROUND_TRUTH_TOPIC, "station_m")
    assert station[-1] > 45.0  # went round the bend
    assert np.abs(lateral).max() < 1.5  # and never near a wall (R = 3.25 m)


def test_pool_run_lands_in_the_papers_table6_range() -> None:
    run = simulate(get_scenario("pool-case-3"))
    target = run.scenario.target_heading_deg
    _, heading = series(run, COMPASS_TOPIC, "heading_deg")
    e = np.array([wrap180(h - target) for h in heading])
    e = e[int(np.argmax(np.abs(e) <= 2.0)) :]
    # Paper Table 6: max 4.4-5.9 deg, std 1.25-1.83 deg.
    assert 3.0 <= np.abs(e).max() <= 7.0
    assert 0.9 <= e.std() <= 2.2


def test_unknown_scenario_and_bad_rates_are_clear_errors() -> None:
    with pytest.raises(ScenarioError, match="unknown scenario 'nope'"):
        get_scenario("nope")
    with pytest.raises(ScenarioError, match="compass rate"):
        replace(get_scenario("pool-calm"), compass_rate_hz=5.0)
    with pytest.raises(ScenarioError, match="pid.kp"):
        replace(get_scenario("pool-calm"), controller_overrides=(("pid.kp", "fast"),)).controller_config()


def test_impossible_scenarios_are_refused() -> None:
    base = get_scenario("pool-calm")
    with pytest.raises(ScenarioError, match="not inside the tunnel"):
        replace(base, start_offset_m=3.5)
    with pytest.raises(ScenarioError, match="recorder_jitter_s"):
        replace(base, recorder_jitter_s=-0.01)
    with pytest.raises(ScenarioError, match="duration"):
        base.with_options(duration_s=0.0)
