"""Robustness of the live loop: probes and the compass falling silent, the drive board's watchdog.

One 18 s live run of paper-case-1 with three faults, far enough apart that
each is over (and the plan back to OK) before the next:

- 3-6 s: the left pair (bow_left, stern_left) silent -> ONE_SIDE from the right wall;
- 8-11 s: three probes silent, only stern_left left -> NO_WALLS, the desired heading held;
- 13-15 s: the compass silent -> no command at all (nothing stale repeated), plans
  NO_HEADING once the heading is older than max_age_s, and the vehicle zeroes
  thrust ``command_timeout_s`` after the last command it applied.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest

from tests.live.conftest import read_topic
from uuvlab.cli import main as cli_main
from uuvlab.logs import open_log
from uuvlab.onboard import ControllerConfig
from uuvlab.replay import replay
from uuvlab.sim.scenarios import get_scenario

pytestmark = [pytest.mark.ros, pytest.mark.xdist_group("ros")]

COMMAND_TIMEOUT_S = 0.3
START_NS = get_scenario("paper-case-1").start_time_ns


@pytest.fixture(scope="module")
def faulty(ros: None, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    # Through the command line this time, as an operator would run it.
    root = tmp_path_factory.mktemp("live-faults")
    bag, summary = root / "faults.bag", root / "faults.json"
    code = cli_main(
        [
            "live-test",
            "--scenario",
            "paper-case-1",
            "--duration",
            "18",
            "--out",
            str(bag),
            "--probe-silence",
            "bow_left,stern_left@3:6",
            "--probe-silence",
            "bow_right,stern_right,bow_left@8:11",
            "--compass-silence",
            "13:15",
            "--command-timeout",
            str(COMMAND_TIMEOUT_S),
            "--check",
            "--json",
            str(summary),
        ]
    )
    assert code == 0
    return {"run": json.loads(summary.read_text()), "bag": bag, "log": open_log(bag)}


def _t(ns: Any) -> Any:
    return (np.asarray(ns, dtype=np.int64) - START_NS) / 1e9


def _plans(log: Any, lo: float, hi: float) -> Any:
    t = _t(log.plan["stamp_ns"])
    return log.plan[(t > lo) & (t < hi)]


def test_the_node_kept_running_and_replays_bit_for_bit(faulty: dict[str, Any]) -> None:
    run, log = faulty["run"], faulty["log"]
    assert run["exit_codes"]["heading node"] == 0  # alive to the end, stopped by our SIGINT
    assert set(_plans(log, 16.0, 18.0)["status"]) == {"OK"}
    result = replay(log)
    assert result.verdict == "IDENTICAL", result.first_divergence
    assert run["replay"]["links"] == "IDENTICAL"  # what --check found
    # The links it followed were recorded by the node (issue 22): which range readings every frame
    # was completed with, in the order the node took them, and the target every output had.
    names = {s.name: s for s in result.signals}
    for name in ("plan.range_order", "plan.target_stamp_ns", "control.target_stamp_ns"):
        assert names[name].identical == names[name].matched > 0, name
    assert log.plan["range_order"].str.fullmatch("[0-3]+").all()
    assert (log.plan["target_stamp_ns"] == START_NS).all()  # the latched target, taken before any frame


def test_every_range_reading_is_in_one_plans_order(faulty: dict[str, Any]) -> None:
    # Nothing is left to a clock or to arrival order: the plans' digits account for every range
    # reading up to the last plan, probe by probe (each probe topic is consumed in stamp order).
    log = faulty["log"]
    digits = "".join(log.plan.sort_values("stamp_ns")["range_order"])
    last = log.plan["stamp_ns"].max()
    r = log.ranges
    for i, probe in enumerate(("bow_right", "stern_right", "bow_left", "stern_left")):
        listed = log.plan[f"{probe}_stamp_ns"].max()
        assert digits.count(str(i)) == int(((r["probe"] == probe) & (r["stamp_ns"] <= listed)).sum()), probe
        assert listed <= last


def test_left_pair_silent_plans_from_one_side(faulty: dict[str, Any]) -> None:
    log = faulty["log"]
    max_age_s = ControllerConfig().planner.max_age_s
    # The last left readings are at 2.96/2.99 s; the node waits max_age_s for them, then plans without them.
    assert len(_plans(log, 3.0, 2.9875 + max_age_s)) == 0
    during = _plans(log, 3.0, 6.0)
    assert len(during) >= 24 and set(during["status"]) == {"ONE_SIDE"}
    assert np.all(
        np.isnan(during[["bow_left_range_m", "stern_left_range_m"]].to_numpy())
        | (_t(during[["bow_left_stamp_ns", "stern_left_stamp_ns"]].to_numpy()) < 3.0)
    )
    assert set(_plans(log, 6.2, 8.0)["status"]) == {"OK"}


def test_three_probes_silent_no_walls_and_the_heading_is_held(faulty: dict[str, Any]) -> None:
    log = faulty["log"]
    before = _plans(log, 7.0, 8.0)
    during = _plans(log, 8.0, 11.0)
    assert len(during) >= 24 and set(during["status"]) == {"NO_WALLS"}
    held = before["desired_heading_deg"].iloc[-1]
    assert set(during["desired_heading_deg"]) == {held}
    assert set(_plans(log, 11.2, 13.0)["status"]) == {"OK"}
    # Commands went on all along (the compass was fine), steering for the held heading.
    c = log.control
    tc = _t(c["stamp_ns"])
    assert len(c[(tc > 8.5) & (tc < 11.0)]) == 49  # 8.55 ... 10.95 s
    assert set(c[(tc > 8.6) & (tc < 11.0)]["desired_heading_deg"]) == {held}


def test_compass_silent_no_new_commands(faulty: dict[str, Any]) -> None:
    log = faulty["log"]
    compass = sorted(log.heading["stamp_ns"].tolist())
    t = _t(compass)
    assert not np.any((t >= 13.0) & (t < 15.0))
    assert len(compass) == 18 * 20 + 1 - 40
    # One command per compass reading, stamped with it: nothing stale was published again.
    for table in (log.control, log.thrusters):
        assert sorted(table["stamp_ns"].tolist()) == compass
    max_age_s = ControllerConfig().planner.max_age_s
    assert set(_plans(log, 12.95 + max_age_s + 0.01, 15.0)["status"]) == {"NO_HEADING"}
    assert set(_plans(log, 13.0, 13.4)["status"]) == {"OK"}
    assert set(_plans(log, 15.2, 16.0)["status"]) == {"OK"}


def test_vehicle_zeroes_thrust_after_the_command_timeout(faulty: dict[str, Any]) -> None:
    run, bag = faulty["run"], faulty["bag"]
    sc = get_scenario("paper-case-1")
    delay_s = sc.transport_latency_s + sc.compute_latency_s
    applied = [
        (round(float(_t(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)), 6), list(m.thrust_n))
        for _lt, m in read_topic(bag, "/sim/thrust_applied")
    ]
    applied.sort()
    # The last command answers the 12.95 s reading; applied after the modelled latency, zeroed COMMAND_TIMEOUT_S later.
    zero_at = round(12.95 + delay_s + COMMAND_TIMEOUT_S, 6)
    zeros = [t for t, thrust in applied if thrust == [0.0, 0.0, 0.0, 0.0]]
    assert zeros == [zero_at]
    before = [t for t, _ in applied if t < zero_at]
    after = [t for t, _ in applied if t > zero_at]
    assert before[-1] == round(12.95 + delay_s, 6)
    assert after[0] == round(15.0 + delay_s, 6)  # the first command after the silence
    assert run["vehicle"]["thrust_zeroed_s"] == [pytest.approx(zero_at, abs=1e-9)]
    assert run["vehicle"]["command_timeout_s"] == COMMAND_TIMEOUT_S
