"""Replay against recorded runs: exactness, what-if, causal links, bad logs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from uuvlab.replay import DIVERGED, IDENTICAL, NOTHING_TO_COMPARE, WITHIN_TOLERANCE, ReplayError, replay, sweep


@pytest.mark.parametrize("fmt", ["ros1", "ros2-mcap", "ros2-sqlite3", "mcap", "mcap-ros1"])
def test_every_format_replays_bit_for_bit(open_sim, fmt: str) -> None:
    log = open_sim("pool-case-1", fmt)
    result = replay(log)
    assert result.verdict == IDENTICAL, result.to_pandas().to_string()
    assert result.order == "links" and result.config_source == "recorded"
    # Every recorded output was re-made, none extra.
    assert all(a == 0 and b == 0 for a, b in result.unmatched.values())
    assert result.signal("control.yaw_moment_nm").matched == len(log.control) > 100
    assert result.signal("plan.alpha3_deg").identical == len(log.plan) > 50


def _first_wrong_branch_stamp(plan: pd.DataFrame, d: float, p: float) -> int:
    """Independently: the first plan where Eq. 21 picks the other branch, from the recorded
    alpha1 and bow offset: heading leans toward the axis by less than half the line of sight."""
    a1 = np.radians(plan["alpha1_deg"].to_numpy())
    x = plan["lateral_offset_m"].to_numpy()
    lam = np.arctan2(-x, p - d * np.cos(a1))
    wrong = (a1 * lam < 0) & (np.abs(lam) > 2 * np.abs(a1)) & plan["status"].isin(["OK", "ONE_SIDE"]).to_numpy()
    assert wrong.any(), "the run never hits the paper rule's wrong branch"
    return int(plan["stamp_ns"].to_numpy()[np.argmax(wrong)])


def test_paper_rule_run_is_identical_only_with_the_paper_rule(open_sim) -> None:
    log = open_sim("pool-paper-rule", "ros1", 60.0)
    recorded = log.controller_config()
    assert recorded.planner.rule == "paper"
    assert replay(log).verdict == IDENTICAL
    geometric = replay(log, overrides={"planner.rule": "geometric"})
    assert geometric.verdict == DIVERGED
    first = geometric.first_divergence
    expected = _first_wrong_branch_stamp(
        log.plan.sort_values("stamp_ns"), recorded.planner.probe_separation_m, recorded.planner.planning_distance_m
    )
    assert first.table == "plan" and first.signal in ("alpha3_deg", "desired_heading_deg")
    assert first.stamp_ns == expected
    assert "sonar" in first.input


def test_changed_gain_diverges_at_the_first_pid_step_with_an_error(open_sim) -> None:
    log = open_sim("pool-case-2", "mcap")
    result = replay(log, overrides={"pid.kp": 0.6})
    assert result.verdict == DIVERGED
    assert result.config.pid.kp == 0.6 and "pid.kp=0.6" in result.config_source
    first = result.first_divergence
    control = log.control.sort_values("stamp_ns")
    # p = kp * e changes at the first compass reading whose error is not zero; plans never change.
    expected = int(control["stamp_ns"].to_numpy()[np.argmax(control["error_deg"].to_numpy() != 0.0)])
    assert first.table == "control" and first.stamp_ns == expected
    assert "compass" in first.input
    # The planner does not depend on the gain in this open-loop re-run.
    assert result.signal("plan.alpha3_deg").identical == result.signal("plan.alpha3_deg").matched


def test_allocator_mode_diverges_only_where_thrust_saturated(open_sim) -> None:
    log = open_sim("pool-case-2", "ros2-mcap")  # saturates now and then at the start
    saturated = log.thrusters["saturated"].to_numpy()
    assert saturated.any() and not saturated.all()
    result = replay(log, overrides={"allocator.mode": "exact"})
    assert result.verdict == DIVERGED
    for s in result.signals:
        if s.table != "thrusters":
            assert s.identical == s.matched, s.name
    both = result.aligned["thrusters"]
    both = both[both["_side"] == "both"]
    differs = np.zeros(len(both), bool)
    for k in range(1, 5):
        differs |= both[f"t{k}_n_recorded"].to_numpy() != both[f"t{k}_n_rerun"].to_numpy()
    assert differs.any()
    assert both["saturated_recorded"].to_numpy()[differs].all()


def test_causal_links_make_a_jittered_recording_exact(open_sim) -> None:
    log = open_sim("pool-recorder-jitter", "ros1")
    links = replay(log)
    by_log_time = replay(log, order="log")
    assert links.order == "links" and links.verdict == IDENTICAL
    assert by_log_time.order == "log" and by_log_time.verdict == DIVERGED
    assert links.order_differences > 0
    # The same scenario without jitter: both orders agree.
    calm = open_sim("pool-case-1", "ros1")
    assert replay(calm).order_differences == 0
    assert replay(calm, order="log").verdict == IDENTICAL


def test_tolerance_mode(open_sim) -> None:
    log = open_sim("pool-case-1", "mcap")
    tiny = replay(log, overrides={"pid.kp": 0.530000000001}, tolerances={"*": 1e-6})
    assert tiny.verdict == WITHIN_TOLERANCE
    assert replay(log, overrides={"pid.kp": 0.530000000001}).verdict == DIVERGED


def test_to_dict_and_to_pandas(open_sim) -> None:
    result = replay(open_sim("pool-case-1", "mcap"))
    d = result.to_dict()
    assert d["verdict"] == IDENTICAL and d["order"] == "links"
    import json

    json.dumps(d)
    table = result.to_pandas()
    assert set(table["signal"]) >= {"plan.alpha3_deg", "control.yaw_moment_nm", "thrusters.t1_n"}
    assert (table["matched"] == table["identical"]).all()


def test_rerun_tables_have_the_recorded_columns(open_sim) -> None:
    from uuvlab.logs import columns

    log = open_sim("pool-case-1", "mcap")
    result = replay(log)
    assert list(result.plan.columns) == list(columns.PLAN)
    assert list(result.control.columns) == list(columns.CONTROL)
    assert list(result.thrusters.columns) == list(columns.THRUSTERS)
    assert np.allclose(result.control["t_s"].to_numpy(), log.control.sort_values("stamp_ns")["t_s"].to_numpy())


def test_sweep(open_sim) -> None:
    log = open_sim("pool-case-1", "mcap")
    rows = sweep(log, {"pid.kp": [0.4, 0.53, 0.7], "allocator.mode": ["paper"]})
    assert list(rows["pid.kp"]) == [0.4, 0.53, 0.7]
    assert list(rows["verdict"]) == [DIVERGED, IDENTICAL, DIVERGED]
    assert rows["rms_yaw_change_nm"].iloc[1] == 0.0
    assert rows["rms_yaw_change_nm"].iloc[0] > 0 and rows["rms_yaw_change_nm"].iloc[2] > 0


def test_log_without_outputs_replays_with_nothing_to_compare(tmp_path) -> None:
    from uuvlab.logs import contract, open_log
    from uuvlab.logs.writers import write_log

    from .conftest import sim_run

    inputs = [
        r
        for r in sim_run("pool-case-1", 30.0).records
        if r.topic in set(contract.SONAR_TOPICS.values()) | {contract.COMPASS_TOPIC, contract.TARGET_TOPIC}
    ]
    log = open_log(write_log(inputs, tmp_path / "inputs.mcap", "mcap"), cache=False)
    result = replay(log)
    assert result.verdict == NOTHING_TO_COMPARE
    assert result.order == "log" and result.config_source.startswith("defaults")
    assert len(result.plan) > 50 and len(result.control) > 100


def test_log_without_ranges_is_a_clear_error(tmp_path) -> None:
    from uuvlab.logs import contract, open_log
    from uuvlab.logs.writers import write_log

    from .conftest import sim_run

    compass_only = [r for r in sim_run("pool-case-1", 30.0).records if r.topic == contract.COMPASS_TOPIC]
    path = write_log(compass_only, tmp_path / "compass.bag", "ros1")
    with pytest.raises(ReplayError) as info:
        replay(open_log(path, cache=False))
    assert "sonar ranges" in str(info.value) and str(path) in str(info.value)
    assert "compass" not in str(info.value).split("no ")[1]
