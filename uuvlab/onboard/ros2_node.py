"""The heading node for ROS 2: ``HeadingController`` as an rclpy node (DESIGN 3.4 and 4).

The rclpy twin of ``ros1_node``: the same topics, the same controller behind
the same lock (``node_core.LockedController``), the same causal-link stamps in
the outputs, so a log recorded live replays bit for bit. What ROS 2 adds:

- QoS per topic: the probes and the compass are subscribed ``best_effort``
  keep-last (as sensor drivers publish them; a reliable publisher matches too),
  the plan, control and thrust outputs are ``reliable``, and ``/heading/target``
  and ``/uuvlab/config`` are ``reliable`` + ``transient_local`` (the ROS 1
  latched topics: a late subscriber gets the last one).
- The config from the ROS 2 parameters ``config_file`` (a JSON or TOML file) or
  ``config`` (the settings as a JSON string), or ``--config FILE``; else the
  paper's defaults. A malformed one stops the node with one line, exit 2.
- Remapping with ``--ros-args -r /compass/heading:=/mavros/compass_hdg``;
  ``use_sim_time`` is rclpy's own parameter (the node reads no clock: every
  output carries its input's stamp).

rclpy and the uuv_msgs types (``ros2_msgs``, built from ``uuvlab/onboard/msg``)
are imported only when the node starts: the onboard package stays standard
library only at import. Needs the ``[ros2]`` extra (rclpy from PyPI)::

    uuvlab-heading-node-ros2 --ros-args -p config_file:=heading.json -r /compass/heading:=/imu/heading
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any, Dict, List, Optional, Sequence

from uuvlab.onboard import PROBES, ControllerConfig, UuvlabError, __version__
from uuvlab.onboard.messages import HeadingPlan, ThrusterCommand, YawControl, payload_fields
from uuvlab.onboard.node_core import (
    NODE_NAME,
    NS_PER_S,
    LockedController,
    config_from_text,
    config_payload,
    fail,
    load_config,
)
from uuvlab.onboard.topics import (
    COMPASS_TOPIC,
    CONFIG_TOPIC,
    CONTROL_TOPIC,
    PLAN_TOPIC,
    SONAR_TOPICS,
    TARGET_TOPIC,
    THRUSTER_TOPIC,
)

PROG = "uuvlab-heading-node-ros2"
#: Keep-last depths. The sensors' is deep enough for a burst while a callback runs; the outputs'
#: large, since a dropped output would be missing from the log and break replay.
SENSOR_DEPTH = 100
OUTPUT_DEPTH = 1000


def qos_profiles() -> Dict[str, Any]:
    """The QoS of each kind of topic: ``sensor``, ``command`` and ``latched`` (rclpy QoSProfile)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return {
        "sensor": QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=SENSOR_DEPTH,
            reliability=ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.VOLATILE,
        ),
        "command": QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=OUTPUT_DEPTH,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.VOLATILE,
        ),
        "latched": QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=1,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        ),
    }


def stamp_ns(msg: Any) -> int:
    """The header stamp of a ROS 2 message in integer nanoseconds."""
    return int(msg.header.stamp.sec) * NS_PER_S + int(msg.header.stamp.nanosec)


def fill(out: Any, stamp: int, value: object) -> Any:
    """A rosidl message filled from a message dataclass: header stamp, then its payload fields."""
    out.header.stamp.sec = stamp // NS_PER_S
    out.header.stamp.nanosec = stamp % NS_PER_S
    for field in payload_fields(type(value)):
        v = getattr(value, field)
        setattr(out, field, list(v) if isinstance(v, tuple) else v)
    return out


class HeadingNode2:
    """The rclpy node: subscriptions, the locked controller, and the publishers."""

    def __init__(self, node: Any, config: ControllerConfig, msgs: Dict[str, Any]) -> None:
        from sensor_msgs.msg import Range
        from std_msgs.msg import String

        qos = qos_profiles()
        self.node = node
        self._msgs = msgs
        self.config = config
        self._core = LockedController(config, self._publish_plan, self._publish_command)
        self._pub_plan = node.create_publisher(msgs["HeadingPlan"], PLAN_TOPIC, qos["command"])
        self._pub_control = node.create_publisher(msgs["YawControl"], CONTROL_TOPIC, qos["command"])
        self._pub_thrust = node.create_publisher(msgs["ThrusterCommand"], THRUSTER_TOPIC, qos["command"])
        self._pub_config = node.create_publisher(String, CONFIG_TOPIC, qos["latched"])
        self._pub_config.publish(String(data=config_payload(config)))
        # rclpy's executor takes the ready subscriptions in the order they were made: the target
        # first (an operator's order waiting beside a compass reading is taken before it), then the
        # probes in probe order, then the compass (readings waiting together are taken in the order
        # a sensor cycle sends them). The outputs record what was taken anyway (range_order, links).
        self._subs: List[Any] = [
            node.create_subscription(msgs["Heading"], TARGET_TOPIC, self._on_target, qos["latched"])
        ]
        self._subs += [
            node.create_subscription(Range, SONAR_TOPICS[p], self._range_callback(p), qos["sensor"]) for p in PROBES
        ]
        self._subs.append(node.create_subscription(msgs["Heading"], COMPASS_TOPIC, self._on_heading, qos["sensor"]))

    @property
    def consumed(self) -> int:
        """How many messages the controller has taken."""
        return self._core.consumed

    def _range_callback(self, probe: str) -> Any:
        def on_range(msg: Any) -> None:
            self._core.on_range(stamp_ns(msg), probe, msg.range, msg.min_range, msg.max_range)

        return on_range

    def _publish_plan(self, plan: HeadingPlan) -> None:
        self._pub_plan.publish(fill(self._msgs["HeadingPlan"](), plan.stamp_ns, plan))

    def _publish_command(self, control: YawControl, cmd: ThrusterCommand) -> None:
        # the command is stamped with its control's stamp: the causal link replay follows
        self._pub_control.publish(fill(self._msgs["YawControl"](), control.stamp_ns, control))
        self._pub_thrust.publish(fill(self._msgs["ThrusterCommand"](), control.stamp_ns, cmd))

    def _on_target(self, msg: Any) -> None:
        self._core.on_target(stamp_ns(msg), msg.heading_deg)

    def _on_heading(self, msg: Any) -> None:
        self._core.on_heading(stamp_ns(msg), msg.heading_deg)


def config_from_parameters(node: Any) -> Optional[ControllerConfig]:
    """The config the parameters ``config_file`` or ``config`` give, or None when both are empty."""
    config_file = str(node.declare_parameter("config_file", "").value or "")
    config_text = str(node.declare_parameter("config", "").value or "")
    if config_file:
        return load_config(config_file)
    if config_text:
        return config_from_text(config_text, "parameter config")
    return None


def _parse(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="uuvlab's heading planner, PID and thrust allocator as a ROS 2 node. "
        "ROS arguments after --ros-args: -p config_file:=FILE, -r old:=new, -p use_sim_time:=true.",
    )
    p.add_argument("--config", help="controller config, JSON or TOML (default: the config_file / config parameters)")
    p.add_argument("--check-config", action="store_true", help="only load and validate the config, print it, exit")
    p.add_argument("--version", action="version", version=__version__)
    return p.parse_args(list(argv))


def _strip_ros_args(argv: List[str]) -> List[str]:
    """The arguments before ``--ros-args`` (and after its closing ``--``), without importing rclpy."""
    out: List[str] = []
    inside = False
    for a in argv:
        if a == "--ros-args":
            inside = True
        elif inside and a == "--":
            inside = False
        elif not inside:
            out.append(a)
    return out


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of ``uuvlab-heading-node-ros2`` / ``python -m uuvlab.onboard.ros2_node``."""
    raw = list(sys.argv[1:] if argv is None else argv)
    args = _parse(_strip_ros_args(raw))
    config: Optional[ControllerConfig] = None
    try:
        if args.config:
            # Before rclpy starts: a bad file must not leave a half-started node on the graph.
            config = load_config(args.config)
        if args.check_config:
            print(json.dumps((config or ControllerConfig()).to_dict(), sort_keys=True))
            return 0
    except UuvlabError as err:
        return fail(PROG, str(err))
    try:
        import rclpy
        from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

        from uuvlab.onboard.ros2_msgs import message_classes
    except ImportError as err:
        return fail(PROG, f"rclpy is not importable ({err}); install uuvlab[ros2]")
    try:
        msgs = message_classes()
    except UuvlabError as err:  # the typesupport could not be built (no compiler, say): one line
        return fail(PROG, str(err))
    rclpy.init(args=[sys.argv[0], *raw])
    node = rclpy.create_node(NODE_NAME)
    try:
        try:
            config = config or config_from_parameters(node) or ControllerConfig()
            heading = HeadingNode2(node, config, msgs)
        except UuvlabError as err:
            return fail(PROG, str(err))
        node.get_logger().info(
            f"uuvlab heading node {__version__} up (rule {config.planner.rule}, "
            f"kp {config.pid.kp:g} ki {config.pid.ki:g} kd {config.pid.kd:g})"
        )
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        try:
            executor.spin()
        except (KeyboardInterrupt, ExternalShutdownException):
            pass  # SIGINT is how the live session stops the node
        print(f"uuvlab heading node down after {heading.consumed} messages", file=sys.stderr)
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
