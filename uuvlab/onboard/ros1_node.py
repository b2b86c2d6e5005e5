"""The heading node: ``HeadingController`` as a rospy node (DESIGN 3.4 and 4).

This is the thin ROS 1 adapter the vehicle runs. It subscribes to the four
probe topics, the compass and the target, hands every message to one
``HeadingController`` under one lock (one event at a time, in the order the
node consumes them), and publishes each plan, control and thrust command with
the causal-link stamps the controller puts in them, so a log recorded live
replays bit for bit. ``/uuvlab/config`` is published latched at start.

The outputs are filled from the controller's message dataclasses field by
field (``messages.payload_fields``), the same fields the .msg files declare.

It imports nothing but the standard library, rospy/genpy and uuvlab.onboard,
and runs with Debian's system Python (``python3-rospy``): the uuv_msgs types
are generated at run time from ``uuvlab/onboard/msg`` with genpy's dynamic
generation, so no catkin build is needed.

Run it on a vehicle (the master must be up)::

    python3 -m uuvlab.onboard.ros1_node --config heading.json \
        /compass/heading:=/mavros/compass_hdg   # ROS remapping renames any topic

Configuration: ``--config FILE`` (JSON, or TOML on Python >= 3.11; the
settings bare or under a ``"controller"`` key), else the private ROS
parameter ``~config`` (a dict, same layout) or ``~config_file``, else the
paper's defaults. A malformed config stops the node before it connects, with
one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any, Dict, List, Optional, Sequence

from uuvlab.onboard import PROBES, ControllerConfig, UuvlabError, __version__
from uuvlab.onboard.messages import HeadingPlan, ThrusterCommand, YawControl, payload_fields
from uuvlab.onboard.node_core import (
    NODE_NAME,
    LockedController,
    NodeConfigError,
    config_from_data,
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

# The default topic contract (DESIGN 4) comes from .topics; rename with ROS remapping (``old:=new``).
# The config helpers live in .node_core, shared with the ROS 2 node; these names stay importable here.
__all__ = [
    "NODE_NAME",
    "HeadingNode",
    "NodeConfigError",
    "config_from_data",
    "header_ns",
    "load_config",
    "main",
    "message_classes",
]

MSG_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "msg")
_NS = 1_000_000_000
_SEPARATOR = "\n" + "=" * 80 + "\n"


def message_classes(msg_dir: str = MSG_DIR) -> Dict[str, Any]:
    """Generate the uuv_msgs classes from the package's .msg files (genpy, no catkin).

    Returns ``{"Heading": cls, "HeadingPlan": cls, ...}``. Each definition is
    handed to genpy with its dependency (std_msgs/Header) appended, as
    ``gendeps --cat`` would, so the md5sums are the ones catkin would compute.
    """
    import genpy.dynamic
    from std_msgs.msg import Header

    header_dep = _SEPARATOR + "MSG: std_msgs/Header\n" + Header._full_text
    classes: Dict[str, Any] = {}
    for name in sorted(os.listdir(msg_dir)):
        if not name.endswith(".msg"):
            continue
        base = name[:-4]
        with open(os.path.join(msg_dir, name), encoding="utf-8") as fh:
            text = fh.read()
        full = text + (header_dep if "Header header" in text else "")
        classes[base] = genpy.dynamic.generate_dynamic("uuv_msgs/" + base, full)["uuv_msgs/" + base]
    return classes


def header_ns(msg: Any) -> int:
    """The header stamp of a ROS message in integer nanoseconds."""
    return int(msg.header.stamp.secs) * _NS + int(msg.header.stamp.nsecs)


class HeadingNode:
    """The subscriptions, the one controller behind one lock (``LockedController``), and the publishers."""

    def __init__(self, config: ControllerConfig, msgs: Dict[str, Any], queue_size: int = 1000) -> None:
        import rospy
        from sensor_msgs.msg import Range
        from std_msgs.msg import String

        self._rospy = rospy
        self._msgs = msgs
        self.config = config
        self._core = LockedController(config, self._publish_plan, self._publish_command)
        # Large queues: a dropped output would be missing from the log and break replay.
        self._pub_plan = rospy.Publisher(PLAN_TOPIC, msgs["HeadingPlan"], queue_size=queue_size)
        self._pub_control = rospy.Publisher(CONTROL_TOPIC, msgs["YawControl"], queue_size=queue_size)
        self._pub_thrust = rospy.Publisher(THRUSTER_TOPIC, msgs["ThrusterCommand"], queue_size=queue_size)
        self._pub_config = rospy.Publisher(CONFIG_TOPIC, String, queue_size=1, latch=True)
        self._pub_config.publish(String(data=config_payload(config)))
        self._subs: List[Any] = [
            rospy.Subscriber(SONAR_TOPICS[p], Range, self._on_range, callback_args=p, queue_size=queue_size)
            for p in PROBES
        ]
        self._subs.append(rospy.Subscriber(COMPASS_TOPIC, msgs["Heading"], self._on_heading, queue_size=queue_size))
        self._subs.append(rospy.Subscriber(TARGET_TOPIC, msgs["Heading"], self._on_target, queue_size=queue_size))

    @property
    def consumed(self) -> int:
        """How many messages the controller has taken."""
        return self._core.consumed

    def _time(self, ns: int) -> Any:
        return self._rospy.Time(ns // _NS, ns % _NS)

    def _message(self, name: str, stamp_ns: int, value: object) -> Any:
        """The genpy ``name`` message of a message dataclass: header stamp, then its payload fields."""
        out = self._msgs[name]()
        out.header.stamp = self._time(stamp_ns)
        for field in payload_fields(type(value)):
            v = getattr(value, field)
            setattr(out, field, list(v) if isinstance(v, tuple) else v)  # genpy keeps arrays as lists
        return out

    def _publish_plan(self, plan: HeadingPlan) -> None:
        self._pub_plan.publish(self._message("HeadingPlan", plan.stamp_ns, plan))

    def _publish_command(self, control: YawControl, cmd: ThrusterCommand) -> None:
        # the command is stamped with its control's stamp: the causal link replay follows
        self._pub_control.publish(self._message("YawControl", control.stamp_ns, control))
        self._pub_thrust.publish(self._message("ThrusterCommand", control.stamp_ns, cmd))

    def _on_target(self, msg: Any) -> None:
        self._core.on_target(header_ns(msg), msg.heading_deg)

    def _on_range(self, msg: Any, probe: str) -> None:
        self._core.on_range(header_ns(msg), probe, msg.range, msg.min_range, msg.max_range)

    def _on_heading(self, msg: Any) -> None:
        self._core.on_heading(header_ns(msg), msg.heading_deg)


def _parse(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="uuvlab-heading-node",
        description="uuvlab's heading planner, PID and thrust allocator as a ROS 1 node. "
        "Rename topics with ROS remapping (old:=new).",
    )
    p.add_argument(
        "--config",
        help="controller config, JSON or TOML (default: ~config / ~config_file params, else the paper's defaults)",
    )
    p.add_argument(
        "--check-config",
        action="store_true",
        help="only load and validate the config, print it as JSON and exit (no master needed)",
    )
    p.add_argument("--version", action="version", version=__version__)
    return p.parse_args(list(argv))


def _fail(problem: str) -> int:
    return fail("uuvlab-heading-node", problem)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of ``uuvlab-heading-node`` / ``python3 -m uuvlab.onboard.ros1_node``."""
    raw = list(sys.argv if argv is None else [sys.argv[0], *argv])
    try:
        import rospy
    except ImportError as err:
        return _fail(f"rospy is not importable ({err}); run with the system Python that has python3-rospy")
    args = _parse(rospy.myargv(raw)[1:])
    config: Optional[ControllerConfig] = None
    try:
        if args.config:
            # Before connecting: a bad file must not leave a half-started node behind.
            config = load_config(args.config)
        if args.check_config:
            print(json.dumps((config or ControllerConfig()).to_dict(), sort_keys=True))
            return 0
        msgs = message_classes()
        rospy.init_node(NODE_NAME, argv=raw)
        if config is None:
            if rospy.has_param("~config"):
                config = config_from_data(rospy.get_param("~config"), "parameter ~config")
            elif rospy.has_param("~config_file"):
                config = load_config(str(rospy.get_param("~config_file")))
            else:
                config = ControllerConfig()
        node = HeadingNode(config, msgs)
    except UuvlabError as err:
        return _fail(str(err))
    rospy.loginfo(
        "uuvlab heading node %s up (rule %s, kp %g ki %g kd %g)",
        __version__,
        config.planner.rule,
        config.pid.kp,
        config.pid.ki,
        config.pid.kd,
    )
    rospy.spin()
    rospy.loginfo("uuvlab heading node down after %d messages", node.consumed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
