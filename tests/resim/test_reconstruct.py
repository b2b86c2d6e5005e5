"""The world rebuilt from a log's own data (issue 13): checked against the scenario the log was
simulated from (its recorded /uuvlab/config, which the reconstruction never reads) and against a
scenario built here through uuvlab.sim's public API."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from uuvlab.logs import empty_table, open_log
from uuvlab.logs.model import MissionLog
from uuvlab.logs.writers import write_log
from uuvlab.onboard import wrap180
from uuvlab.resim.identify import IdentificationError, identify_yaw
from uuvlab.resim.priors import thrust_speed_mps
from uuvlab.resim.reconstruct import ReconstructedWorld, world_from_log
from uuvlab.sim import get_scenario, simulate
from uuvlab.sim.vehicle import VehicleParams

ROOT = Path(__file__).resolve().parents[2] / "datasets"
Pool = tuple[MissionLog, ReconstructedWorld]


def scenario_of(log: MissionLog) -> dict[str, Any]:
    """The scenario the simulator recorded (the truth; the rebuild never reads it)."""
    data: dict[str, Any] = json.loads(log.config_json or "{}")["scenario"]
    return data


def truth_start_station(log: MissionLog) -> float:
    return float(scenario_of(log)["start_station_m"])


def rebuild(log: MissionLog, *, use_ground_truth: bool = False) -> ReconstructedWorld:
    return world_from_log(log, identify_yaw(log, compass_delay_s=0.0), use_ground_truth=use_ground_truth)


@pytest.fixture(scope="module")
def pool() -> Pool:
    log = open_log(ROOT / "pool-campaign" / "01-case1-left.bag")
    return log, rebuild(log)


def test_a_pool_tunnel_start_and_sensors_come_back_from_the_readings(pool: Pool) -> None:
    log, world = pool
    truth, sc = scenario_of(log), world.scenario
    assert sc.half_width_m == pytest.approx(truth["half_width_m"], abs=0.01)
    assert sc.start_offset_m == pytest.approx(truth["start_offset_m"], abs=0.05)
    assert len(sc.legs) == 1 and not world.tunnel.bend
    assert abs(wrap180(sc.legs[0][1] - truth["legs"][0][1])) < 0.5
    assert sc.initial_heading_deg == pytest.approx(truth["initial_heading_deg"], abs=1.0)  # 0.3 deg noise
    assert sc.compass.noise_std_deg == pytest.approx(truth["compass"]["noise_std_deg"], rel=0.15)
    assert sc.sonar.noise_std_m == pytest.approx(truth["sonar"]["noise_std_m"], abs=0.002)
    assert sc.sonar.dropout_probability == pytest.approx(truth["sonar"]["dropout_probability"], abs=0.005)
    assert sc.compass_rate_hz == truth["compass_rate_hz"] and sc.sonar_rate_hz == truth["sonar_rate_hz"]
    assert sc.gust_std_nm == pytest.approx(truth["gust_std_nm"], rel=0.25)
    assert sc.transport_latency_s == pytest.approx(truth["transport_latency_s"])
    assert sc.compute_latency_s == pytest.approx(truth["compute_latency_s"])
    assert sc.mode == "full" and sc.target_heading_deg == truth["target_heading_deg"]
    assert dict(sc.controller_overrides) == dict(map(tuple, truth["controller_overrides"]))


def test_the_yaw_row_is_the_identified_one(pool: Pool) -> None:
    _log, world = pool
    v, m = world.scenario.vehicle, world.model
    assert v.m_psi == pytest.approx(m.yaw_inertia_kgm2.value)
    assert v.linear_damping_yaw >= 0 and v.quadratic_damping_yaw >= 0
    assert world.scenario.yaw_disturbance_nm == m.disturbance_moment_nm.value


def test_the_world_runs_in_the_simulator_and_says_what_it_assumed(pool: Pool) -> None:
    log, world = pool
    run = simulate(world.scenario, duration_s=3.0)
    assert len(run.topic("/compass/heading")) == 61
    data = json.loads(json.dumps(world.to_dict()))
    assert data["tunnel"]["bend"] is False
    assert data["scenario"]["half_width_m"] == world.scenario.half_width_m
    assert any("straight" in n for n in world.notes)
    assert any("ground truth not read" in n for n in world.notes)  # issue 23: /sim/* only when asked
    assert all(isinstance(n, str) and n for n in data["notes"])
    assert "scenario" in json.loads(log.config_json or "{}")  # read by the test only, never by the rebuild


def test_a_bend_shows_in_the_ranges_and_becomes_legs() -> None:
    log = open_log(ROOT / "pool-campaign" / "13-bend.mcap")
    world = rebuild(log)
    assert world.tunnel.bend and len(world.scenario.legs) > 2
    first, last = world.scenario.legs[0], world.scenario.legs[-1]
    # The scenario: 20 m along 0 deg, six 2 m legs of 5 deg more each, then 30 deg.
    assert abs(wrap180(first[1])) < 1.0
    assert abs(wrap180(last[1] - 30.0)) < 1.5
    assert world.scenario.start_station_m == truth_start_station(log)  # both count stations from the origin
    assert first[0] == pytest.approx(20.0, abs=3.0)
    assert world.scenario.target_follows_axis
    assert any("a bend" in n for n in world.notes)


def test_a_dead_probe_leaves_one_side_and_the_planner_half_width() -> None:
    log = open_log(ROOT / "pool-campaign" / "08-dead-probe.mcap")
    world = rebuild(log)
    truth = scenario_of(log)
    assert world.scenario.sonar.dead_probe == "stern_left"
    config = log.controller_config()
    assert config is not None
    assert world.scenario.half_width_m == config.planner.tunnel_half_width_m
    assert world.scenario.start_offset_m == pytest.approx(truth["start_offset_m"], abs=0.05)
    assert any("only the right side" in n for n in world.notes)


def test_a_paper_run_is_rebuilt_in_the_kinematic_mode_when_ground_truth_is_asked_for() -> None:
    log = open_log(ROOT / "paper" / "case-2.mcap")
    world = rebuild(log, use_ground_truth=True)
    truth = scenario_of(log)
    assert world.scenario.mode == "paper" and world.scenario.paper_speed_mps == truth["paper_speed_mps"]
    assert world.scenario.start_offset_m == pytest.approx(truth["start_offset_m"], abs=0.05)
    assert abs(wrap180(world.scenario.legs[0][1] - truth["legs"][0][1])) < 0.2
    assert world.scenario.compass.noise_std_deg < 0.01 and world.scenario.sonar.noise_std_m < 1e-4


def test_without_velocities_the_surge_speed_is_the_priors_and_sway_the_simulators_default() -> None:
    log = open_log(ROOT / "paper" / "case-1.bag").with_tables(ground_truth=empty_table("ground_truth"))
    world = rebuild(log)
    assert world.scenario.mode == "full"
    prior = world.surge
    assert prior is not None and "walls" in prior.source and abs(prior.value_mps - 1.0) < 0.1  # the paper's 1 m/s
    # the surge damping refitted so that the cruise thrust (20 N) gives the prior's speed
    assert thrust_speed_mps(20.0, world.scenario.vehicle) == pytest.approx(prior.value_mps)
    assert world.scenario.vehicle.quadratic_damping_sway == VehicleParams().quadratic_damping_sway
    assert any("ground truth not read" in n for n in world.notes)


def test_a_narrow_turned_tunnel_built_here_is_found(tmp_path: Path) -> None:
    sc = replace(
        get_scenario("pool-calm"),
        legs=((80.0, 40.0),),
        half_width_m=2.0,
        start_offset_m=0.6,
        initial_heading_deg=45.0,
        target_heading_deg=40.0,
        duration_s=20.0,
    )
    path = write_log(simulate(sc).records, tmp_path / "narrow.mcap", "mcap")
    world = rebuild(open_log(path))
    assert world.scenario.half_width_m == pytest.approx(2.0, abs=0.01)
    assert world.scenario.start_offset_m == pytest.approx(0.6, abs=0.03)
    assert abs(wrap180(world.scenario.legs[0][1] - 40.0)) < 0.3
    assert world.scenario.initial_heading_deg == pytest.approx(45.0, abs=1e-6)  # a noise-free compass


def test_a_log_without_compass_is_refused_by_name() -> None:
    log = open_log(ROOT / "paper" / "case-3")
    model = identify_yaw(log, compass_delay_s=0.0)
    with pytest.raises(IdentificationError, match=r"case-3: cannot identify the yaw model: no compass readings"):
        world_from_log(log.with_tables(heading=empty_table("heading")), model)


def test_a_real_log_without_walls_gets_a_world_whose_notes_say_so() -> None:
    log = open_log(Path(__file__).resolve().parents[1] / "data" / "ardusub" / "small.BIN")
    world = world_from_log(log, identify_yaw(log))
    assert any(n.startswith("identification warning: M_psi is poorly determined") for n in world.notes)
    assert any("no plan reads a wall" in n for n in world.notes)
    assert any("no usable recorded controller config" in n for n in world.notes)
    assert len(simulate(world.scenario, duration_s=1.0).topic("/compass/heading")) > 0


def test_a_cross_current_shows_as_the_crab_angle_and_is_rebuilt() -> None:
    log = open_log(ROOT / "pool-campaign" / "06-cross-current.bag")
    world = rebuild(log)
    truth = scenario_of(log)  # 0.06 m/s toward the right wall, varying by 0.01 m/s
    assert world.scenario.current_cross_mps == pytest.approx(truth["current_cross_mps"], abs=0.01)
    assert world.scenario.current_along_mps == 0.0
    assert any(n.startswith("cross current +0.0") for n in world.notes)
    still = rebuild(open_log(ROOT / "paper" / "case-2.mcap"))  # no current, no sway: the crab angle is 0
    assert abs(still.scenario.current_cross_mps) < 0.001
