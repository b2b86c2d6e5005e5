"""A 60 s closed loop on a real ROS 1 master: recorder, heading node, simulated vehicle.

One live run of paper-case-1 (module fixture, about 10 s of wall time) and the
pure-Python simulation of the same scenario and seed. The bag must open in
``uuvlab inspect``, replay IDENTICAL through its causal links, hold every
message the vehicle sent, and show the same physics as ``simulate``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tests.live.conftest import ESTABLISHED, KINDS, LISTEN, Watcher, read_topic
from uuvlab.cli import main as cli_main
from uuvlab.live.run import RECORDED_TOPICS, live_test
from uuvlab.logs import open_log
from uuvlab.logs.writers import write_log
from uuvlab.metrics.score import score_run
from uuvlab.onboard import PROBES
from uuvlab.replay import replay
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario

pytestmark = [pytest.mark.ros, pytest.mark.xdist_group("ros")]

SCENARIO = "paper-case-1"
DURATION_S = 60.0
TABLE6 = ("max_abs_deviation_deg", "mean_deviation_deg", "std_deviation_deg")


@pytest.fixture(scope="module")
def live(ros: None, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    root = tmp_path_factory.mktemp("live")
    bag = root / "live.bag"
    with Watcher() as seen:
        run = live_test(SCENARIO, DURATION_S, bag)
    sim_bag = write_log(simulate(get_scenario(SCENARIO), duration_s=DURATION_S).records, root / "sim.bag", "ros1")
    return {"run": run, "bag": bag, "log": open_log(bag), "sim": open_log(sim_bag), "seen": seen, "root": root}


def test_every_process_ran_on_loopback_only(live: dict[str, Any]) -> None:
    seen = live["seen"]
    assert set(seen.kinds) == set(KINDS), seen.kinds
    assert all(len(pids) == 1 for pids in seen.kinds.values())
    port = live["run"].port
    for env in seen.env.values():
        assert env["ROS_MASTER_URI"] == f"http://127.0.0.1:{port}/"
        assert env["ROS_IP"] == env["ROS_HOSTNAME"] == "127.0.0.1"
    assert seen.sockets and seen.recorder_api_port
    for s in seen.sockets:
        assert s.table in ("tcp", "udp"), s  # no IPv6 socket at all
        if s.state == ESTABLISHED:
            assert (s.local, s.remote) == ("127.0.0.1", "127.0.0.1"), s
        elif s.local != "127.0.0.1":
            # roscpp's xmlrpcpp binds its XML-RPC server to INADDR_ANY whatever ROS_IP says (no option);
            # the recorder advertises it as 127.0.0.1 and only loopback peers ever connect to it.
            assert (s.kind, s.state, s.local_port) == ("recorder", LISTEN, seen.recorder_api_port), s
    assert any(s.state == ESTABLISHED for s in seen.sockets if s.kind == "heading node")


def test_every_process_stopped_cleanly_in_order(live: dict[str, Any]) -> None:
    codes = live["run"].exit_codes
    assert list(codes) == ["recorder", "heading node", "vehicle node", "master"]
    # SIGINT: recorder and rospy nodes exit 0 (the bag closed); rosmaster ends on SIGTERM.
    assert codes["recorder"] == codes["heading node"] == codes["vehicle node"] == 0
    assert codes["master"] in (0, -15)
    assert not Path(str(live["bag"]) + ".active").exists()


def test_bag_opens_in_uuvlab_inspect(live: dict[str, Any], capsys: pytest.CaptureFixture[str]) -> None:
    assert cli_main(["inspect", str(live["bag"])]) == 0
    out = capsys.readouterr().out
    for topic in RECORDED_TOPICS:
        assert topic in out
    assert "format:    ros1" in out


def test_bag_holds_every_message_the_vehicle_sent(live: dict[str, Any]) -> None:
    log, v = live["log"], live["run"].vehicle
    for topic, sent in v["published"].items():
        # Counted by rosbags, not by uuvlab's own reader.
        assert len(read_topic(live["bag"], topic)) == sent, topic
    compass = int(DURATION_S * 20) + 1
    frames = int(DURATION_S * 10)
    assert v["published"]["/compass/heading"] == compass
    assert len(log.control) == len(log.thrusters) == v["commands_received"] == compass
    assert len(log.plan) == v["plans_received"] == frames
    assert v["commands_missed"] == v["plans_missed"] == v["commands_late"] == 0
    assert v["thrust_zeroed_s"] == []
    assert len(read_topic(live["bag"], "/uuvlab/config")) == 1


def test_replay_follows_the_links_bit_for_bit(live: dict[str, Any], capsys: pytest.CaptureFixture[str]) -> None:
    log = live["log"]
    result = replay(log)
    assert result.verdict == "IDENTICAL"
    assert result.order == "links" and result.links_used == len(log.heading)
    assert result.config_source == "recorded"
    assert result.recorded_config == get_scenario(SCENARIO).controller_config()
    recorded = {"plan": len(log.plan), "control": len(log.control), "thrusters": len(log.thrusters)}
    assert result.signals
    for s in result.signals:
        assert s.identical == s.matched == recorded[s.name.split(".")[0]], s.name
    assert all(a == b == 0 for a, b in result.unmatched.values())
    # And the command line says so too (exit 0).
    assert cli_main(["replay", str(live["bag"])]) == 0
    assert "IDENTICAL" in capsys.readouterr().out


def _misplaced_by_log_order(log: Any) -> int:
    """Compass readings whose log-order predecessor frame is not the plan they used (counted by hand).

    In log order a frame is complete at the file position of the last of the four readings
    its plan lists (the recorder's receive order, not the node's).
    """
    ranges, plans, control, heading = log.ranges, log.plan, log.control, log.heading
    seq_of = {(p, st): sq for p, st, sq in zip(ranges["probe"], ranges["stamp_ns"].tolist(), ranges["seq"].tolist())}
    completing_seq = {}  # plan stamp -> file position of the reading that completes its frame in log order
    for row in plans.itertuples():
        completing_seq[row.stamp_ns] = max(seq_of[(p, getattr(row, f"{p}_stamp_ns"))] for p in PROBES)
    order = sorted((seq, stamp) for stamp, seq in completing_seq.items())
    seqs = np.array([s for s, _ in order])
    stamps = [st for _, st in order]
    link = dict(zip(control["stamp_ns"].tolist(), control["plan_stamp_ns"].tolist()))
    misplaced = 0
    for stamp, seq in zip(heading["stamp_ns"].tolist(), heading["seq"].tolist()):
        k = int(np.searchsorted(seqs, seq))
        by_log = stamps[k - 1] if k > 0 else 0
        misplaced += by_log != link[stamp]
    return misplaced


def test_log_time_order_is_reported(live: dict[str, Any]) -> None:
    log = live["log"]
    linked = replay(log)
    by_log = replay(log, order="log")
    misplaced = _misplaced_by_log_order(log)
    assert linked.order_differences == misplaced
    assert by_log.order == "log"
    # Log order places a compass reading before or after the wrong frame exactly when it differs.
    # (The order of range readings across probe topics may differ too: with all four fresh the
    # frames hold the same readings, but plan.range_order, what the node recorded, then differs.)
    values = [s for s in by_log.signals if s.name != "plan.range_order"]
    assert all(s.identical == s.matched for s in values) == (misplaced == 0)
    (live["root"] / "order.json").write_text(json.dumps({"misplaced": misplaced, "compass": len(log.heading)}))
    print(
        f"\nlive run: log-time order differs from the node's for {misplaced} of {len(log.heading)} compass "
        f"readings; log-order replay verdict {by_log.verdict}"
    )


def test_table6_and_path_match_the_pure_simulation(live: dict[str, Any]) -> None:
    log, sim = live["log"], live["sim"]
    a, b = score_run(log), score_run(sim)
    for name in TABLE6 + ("settling_time_s", "gt_lateral_max_abs_m", "gt_lateral_final_m", "alpha3_initial_deg"):
        assert a.figures[name] == b.figures[name], name
    # The path, the sensor readings and every output: same stamps, same bits (lockstep, same RK4 cuts).
    for table, cols in (
        ("ground_truth", ("x_m", "y_m", "heading_deg", "lateral_offset_m", "station_m")),
        ("heading", ("heading_deg",)),
        ("ranges", ("range_m",)),
        ("plan", ("alpha3_deg", "desired_heading_deg", "heading_stamp_ns")),
        ("control", ("yaw_moment_nm", "plan_stamp_ns")),
        ("thrusters", ("t1_n", "t4_n")),
    ):
        # Sorted by stamp: the file order is the recorder's receive order, which the transport shuffles.
        x = getattr(log, table).sort_values("stamp_ns", kind="stable")
        y = getattr(sim, table).sort_values("stamp_ns", kind="stable")
        assert len(x) == len(y), table
        assert x["stamp_ns"].tolist() == y["stamp_ns"].tolist(), table
        for c in cols:
            assert x[c].tolist() == y[c].tolist(), f"{table}.{c}"
    assert abs(b.figures["gt_lateral_final_m"]) < 0.1  # and the run is a real one: it reached the axis
    # What the transport does change: the log times (the recorder stamps on receipt from its /clock).
    lag = (log.heading["log_time_ns"].to_numpy() - log.heading["stamp_ns"].to_numpy()) / 1e9
    sim_lag = (sim.heading["log_time_ns"].to_numpy() - sim.heading["stamp_ns"].to_numpy()) / 1e9
    assert np.all(sim_lag == 0.002)  # the runner's modelled transport latency
    print(
        f"\nrecorder log time - stamp, compass: median {np.median(lag) * 1e3:.1f} ms, "
        f"min {lag.min() * 1e3:.1f} ms, max {lag.max() * 1e3:.1f} ms"
    )
