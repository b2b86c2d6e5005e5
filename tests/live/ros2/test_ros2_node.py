"""The ROS 2 heading node on a real ROS 2 graph: types, QoS, links, config errors (issue 24)."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any

import pytest

from tests.live.ros2.conftest import REPO_ROOT, Graph, wait_exit
from uuvlab.onboard import PROBES
from uuvlab.onboard.topics import (
    COMPASS_TOPIC,
    CONFIG_TOPIC,
    CONTROL_TOPIC,
    PLAN_TOPIC,
    SONAR_TOPICS,
    TARGET_TOPIC,
    THRUSTER_TOPIC,
)

pytestmark = [pytest.mark.ros, pytest.mark.xdist_group("ros2")]

SYSTEM_PYTHON = "/usr/bin/python3"
NS = 1_000_000_000
FIRST_NS = 2_900_000_000
# genpy's ROS 1 type names -> rosidl's (the same wire types; only the spelling differs)
_ROS1_TO_ROS2 = {"float64": "double", "bool": "boolean"}


def _ros1_fields() -> dict[str, dict[str, str]]:
    """Each uuv_msgs type's fields as ROS 1 defines them: genpy's classes, made by the ROS 1 node."""
    code = (
        "import json; from uuvlab.onboard.ros1_node import message_classes; "
        "print(json.dumps({k: dict(zip(v.__slots__, v._slot_types)) for k, v in message_classes().items()}))"
    )
    if not os.access(SYSTEM_PYTHON, os.X_OK):
        pytest.skip("no system Python with python3-rospy: `make setup` installs the system packages")
    done = subprocess.run([SYSTEM_PYTHON, "-c", code], cwd=REPO_ROOT, capture_output=True, text=True, timeout=120)
    if done.returncode != 0:
        pytest.skip(f"genpy is not importable ({done.stderr.strip()[-200:]}): `make setup` installs python3-genpy")
    out: dict[str, dict[str, str]] = json.loads(done.stdout)
    return out


def test_messages_equal_the_ros1_definitions_field_for_field(uuv_msgs: dict[str, Any]) -> None:
    ros1 = _ros1_fields()
    assert set(ros1) == set(uuv_msgs)
    for name, cls in uuv_msgs.items():
        ros2 = cls.get_fields_and_field_types()
        expected = {
            field: _ROS1_TO_ROS2.get(typ.split("[")[0], typ.split("[")[0])
            + (typ[typ.index("[") :] if "[" in typ else "")
            for field, typ in ros1[name].items()
        }
        assert list(ros2) == list(expected), name  # same fields, same order
        assert ros2 == expected, name


def test_rihs01_hashes_are_the_recorded_ones_and_rosbags(uuv_msgs: dict[str, Any]) -> None:
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    from uuvlab.onboard.ros2_msgs import MSG_DIR, RIHS01, type_hashes

    store = get_typestore(Stores.ROS2_KILTED)
    store.register(
        {
            k: v
            for name in RIHS01
            for k, v in get_types_from_msg(
                (Path(MSG_DIR) / f"{name}.msg").read_text(encoding="utf-8"), f"uuv_msgs/msg/{name}"
            ).items()
        }
    )
    assert type_hashes() == RIHS01
    assert {name: store.hash_rihs01(f"uuv_msgs/msg/{name}") for name in RIHS01} == RIHS01


def _heading(cls: Any, stamp_ns: int, deg: float) -> Any:
    msg = cls()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, NS)
    msg.heading_deg = deg
    return msg


def _range(stamp_ns: int, range_m: float) -> Any:
    from sensor_msgs.msg import Range

    msg = Range()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, NS)
    msg.range, msg.min_range, msg.max_range = range_m, 0.2, 10.0
    return msg


def test_node_links_qos_parameters_and_remapping(graph: Graph, uuv_msgs: dict[str, Any], tmp_path: Path) -> None:
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    from uuvlab.onboard.ros2_msgs import RIHS01
    from uuvlab.onboard.ros2_node import qos_profiles

    cfg = tmp_path / "heading.json"
    cfg.write_text(json.dumps({"controller": {"pid": {"kp": 0.6}}}), encoding="utf-8")
    compass = "/imu/heading"
    graph.start(
        ["--ros-args", "-p", f"config_file:={cfg}", "-p", "use_sim_time:=true", "-r", f"{COMPASS_TOPIC}:={compass}"]
    )
    node = graph.node
    qos = qos_profiles()
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    got: dict[str, list[Any]] = {"plan": [], "control": [], "command": [], "config": []}
    node.create_subscription(uuv_msgs["HeadingPlan"], PLAN_TOPIC, got["plan"].append, qos["command"])
    node.create_subscription(uuv_msgs["YawControl"], CONTROL_TOPIC, got["control"].append, qos["command"])
    node.create_subscription(uuv_msgs["ThrusterCommand"], THRUSTER_TOPIC, got["command"].append, qos["command"])
    node.create_subscription(String, CONFIG_TOPIC, got["config"].append, latched)
    target = node.create_publisher(uuv_msgs["Heading"], TARGET_TOPIC, latched)
    target.publish(_heading(uuv_msgs["Heading"], 1 * NS, 90.0))
    sonar = {p: node.create_publisher(type(_range(0, 1.0)), SONAR_TOPICS[p], qos["command"]) for p in PROBES}
    heading = node.create_publisher(uuv_msgs["Heading"], compass, qos["command"])
    # the config is latched: it arrives once the node is up, whenever this node subscribed
    graph.spin_until(lambda: bool(got["config"]), "/uuvlab/config")
    assert json.loads(got["config"][0].data)["controller"]["pid"]["kp"] == 0.6
    # every subscription matched (the target's transient_local one included) before anything is sent
    graph.spin_until(
        lambda: all(pub.get_subscription_count() for pub in [*sonar.values(), heading, target]), "subscriptions"
    )
    graph.spin_until(lambda: bool(node.get_subscriptions_info_by_topic(TARGET_TOPIC)), "target subscription")

    # The latched target reaches the node some time after the match: compass readings until a
    # control says it had the target (each answered before the next is sent)
    first_ns = FIRST_NS
    while True:
        before = len(got["control"])
        heading.publish(_heading(uuv_msgs["Heading"], first_ns, 88.0))  # fresh for the frame at 3 s
        graph.spin_until(lambda: len(got["control"]) > before, "a command")  # noqa: B023 (called at once)
        if got["control"][-1].target_stamp_ns == 1 * NS:
            break
        first_ns += 1_000_000
    done = len(got["control"])
    graph.spin_until(lambda: len(got["command"]) == done, "the commands so far")
    for i, p in enumerate(PROBES):
        sonar[p].publish(_range(3 * NS + i, 3.0 + 0.01 * i))
        graph.spin_until(lambda i=i: got["plan"] or i < len(PROBES) - 1, "a plan")  # one reading at a time
    graph.spin_until(lambda: bool(got["plan"]), "the plan")
    heading.publish(_heading(uuv_msgs["Heading"], 4 * NS, 89.0))
    graph.spin_until(lambda: len(got["command"]) == len(got["control"]) == done + 1, "the command after the plan")

    plan = got["plan"][0]
    assert plan.heading_stamp_ns == first_ns and plan.target_stamp_ns == 1 * NS
    assert list(plan.range_stamps_ns) == [3 * NS + i for i in range(4)]
    assert plan.range_order == "0123" and plan.status == "OK"
    second = got["control"][-1]
    assert second.plan_stamp_ns == 3 * NS + 3 and second.target_stamp_ns == 1 * NS
    assert second.desired_heading_deg == plan.desired_heading_deg
    assert [c.header.stamp.sec for c in got["command"]][-2:] == [2, 4]
    assert got["control"][-2].desired_heading_deg == 90.0  # the target, before any plan

    # QoS and types as the graph sees them
    def one(infos: list[Any]) -> Any:
        (info,) = [i for i in infos if i.node_name == "uuvlab_heading"]
        return info

    for topic, name in (
        (PLAN_TOPIC, "HeadingPlan"),
        (CONTROL_TOPIC, "YawControl"),
        (THRUSTER_TOPIC, "ThrusterCommand"),
    ):
        info = one(node.get_publishers_info_by_topic(topic))
        assert info.qos_profile.reliability == ReliabilityPolicy.RELIABLE, topic
        assert info.qos_profile.durability == DurabilityPolicy.VOLATILE, topic
        assert info.topic_type == f"uuv_msgs/msg/{name}" and str(info.topic_type_hash) == RIHS01[name], topic
    info = one(node.get_publishers_info_by_topic(CONFIG_TOPIC))
    assert info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
    info = one(node.get_subscriptions_info_by_topic(TARGET_TOPIC))
    assert info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert info.qos_profile.reliability == ReliabilityPolicy.RELIABLE
    for topic in [compass, *SONAR_TOPICS.values()]:
        info = one(node.get_subscriptions_info_by_topic(topic))
        assert info.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT, topic
    assert not node.get_subscriptions_info_by_topic(COMPASS_TOPIC)  # remapped away


@pytest.mark.parametrize("how", ["--config", "parameter"])
def test_malformed_config_stops_with_one_line_and_exit_2(graph: Graph, tmp_path: Path, how: str) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"pid": {"kp": -1.0}}), encoding="utf-8")
    args = ["--config", str(bad)] if how == "--config" else ["--ros-args", "-p", f"config_file:={bad}"]
    code, out = wait_exit(graph.start(args))
    lines = [line for line in out.splitlines() if line.strip() and "duplicate entry point" not in line]
    assert code == 2, out
    assert lines == [f"uuvlab-heading-node-ros2: error: config {bad}: config key 'pid.kp': must be >= 0, got -1.0"]


def test_a_typesupport_that_cannot_be_built_stops_with_one_line(uuv_msgs: dict[str, Any], tmp_path: Path) -> None:
    import sys

    # no compiler on PATH and an empty cache: the build fails at its first compile
    env = {**os.environ, "PATH": str(tmp_path / "no-bin"), "UUVLAB_ROS2_MSGS_DIR": str(tmp_path / "cache")}
    done = subprocess.run(
        [sys.executable, "-m", "uuvlab.onboard.ros2_node"],
        env=env,
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    lines = [line for line in done.stderr.splitlines() if line.strip() and "duplicate entry point" not in line]
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1 and lines[0].startswith("uuvlab-heading-node-ros2: error: compiling "), lines
    assert "cannot run gcc" in lines[0]
    assert [p.name for p in (tmp_path / "cache").iterdir()] == [".lock"]  # no half-built package left
