"""The simulated vehicle's side of ROS: its publishers, its subscriptions and the lockstep hand-off.

``RosIO`` turns the runner's contract messages into ROS messages and back.
The heading node answers each compass reading with a thruster command and
each sonar frame with a plan; the vehicle waits for those answers (up to a
wall-time bound) before it moves simulated time on, so the callbacks'
threads see the messages in the order the vehicle sent them.

rospy and the message classes are imported only when a ``RosIO`` is made:
the module imports under any Python, the node itself only under the system
one with ``python3-rospy``.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

from uuvlab.onboard import ThrusterCommand
from uuvlab.onboard.messages import UUV_MSGS, payload_fields
from uuvlab.onboard.ros1_node import header_ns
from uuvlab.onboard.topics import (
    COMPASS_TOPIC,
    GROUND_TRUTH_TOPIC,
    PLAN_TOPIC,
    SONAR_TOPICS,
    TARGET_TOPIC,
    THRUST_APPLIED_TOPIC,
    THRUSTER_TOPIC,
)

CLOCK_TOPIC = "/clock"
_NS = 1_000_000_000
_QUEUE = 1000  # nothing may be dropped: the recorder must see every message

#: The uuv_msgs type of each message dataclass the vehicle publishes (HeadingReading -> "Heading").
_UUV_TYPE: dict[type, str] = {cls: name for name, cls in UUV_MSGS.items()}


class RosIO:
    """Publishers, the thruster and plan subscriptions, and the lockstep hand-off of their answers."""

    def __init__(self, msgs: dict[str, Any]) -> None:
        import rospy
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import Range

        self.rospy = rospy
        self.msgs = msgs
        self._Range = Range
        self._Clock = Clock
        q = _QUEUE
        self.clock_pub = rospy.Publisher(CLOCK_TOPIC, Clock, queue_size=q, latch=True)
        self.pubs = {topic: rospy.Publisher(topic, Range, queue_size=q) for topic in SONAR_TOPICS.values()}
        self.pubs[COMPASS_TOPIC] = rospy.Publisher(COMPASS_TOPIC, msgs["Heading"], queue_size=q)
        self.pubs[TARGET_TOPIC] = rospy.Publisher(TARGET_TOPIC, msgs["Heading"], queue_size=q, latch=True)
        self.pubs[GROUND_TRUTH_TOPIC] = rospy.Publisher(GROUND_TRUTH_TOPIC, msgs["GroundTruth"], queue_size=q)
        self.pubs[THRUST_APPLIED_TOPIC] = rospy.Publisher(THRUST_APPLIED_TOPIC, msgs["ThrusterCommand"], queue_size=q)
        self.published: dict[str, int] = dict.fromkeys(self.pubs, 0)
        self._cond = threading.Condition()
        self._cmds: dict[int, ThrusterCommand] = {}
        self.received = 0
        self.sub = rospy.Subscriber(
            THRUSTER_TOPIC, msgs["ThrusterCommand"], self._on_command, queue_size=q, tcp_nodelay=True
        )
        self._plans: set[int] = set()
        self.plans_received = 0
        self.plan_sub = rospy.Subscriber(PLAN_TOPIC, msgs["HeadingPlan"], self._on_plan, queue_size=q, tcp_nodelay=True)

    def is_shutdown(self) -> bool:
        """Whether the node is shutting down (SIGINT/SIGTERM): the loop stops at once."""
        return bool(self.rospy.is_shutdown())

    def stamp(self, ns: int) -> Any:
        """A ``rospy.Time`` of integer nanoseconds."""
        return self.rospy.Time(ns // _NS, ns % _NS)

    def _on_command(self, msg: Any) -> None:
        stamp = header_ns(msg)
        cmd = ThrusterCommand(tuple(msg.thrust_n), msg.scale, msg.saturated, msg.yaw_saturated, stamp)
        with self._cond:
            self.received += 1
            self._cmds[stamp] = cmd
            self._cond.notify_all()

    def _on_plan(self, msg: Any) -> None:
        stamp = header_ns(msg)
        with self._cond:
            self.plans_received += 1
            self._plans.add(stamp)
            self._cond.notify_all()

    def _wait(self, ready: Callable[[], bool], timeout_s: float) -> bool:
        """Wait (holding ``_cond``) until ``ready()``: ``timeout_s`` of wall time at a time, and on
        for as long as the heading node is still connected. A loaded machine makes the node slow,
        not gone; only a node whose connection dropped (or our shutdown) ends the wait unanswered.
        The run as a whole is bounded by its orchestrator (``live-test --timeout``)."""
        while not self._cond.wait_for(ready, timeout_s):
            if timeout_s <= 0 or self.rospy.is_shutdown() or self.sub.get_num_connections() == 0:
                return False
        return True

    def wait_plan(self, stamp_ns: int, timeout_s: float) -> bool:
        """Whether the plan of the sonar frame stamped ``stamp_ns`` came (see ``_wait``)."""
        with self._cond:
            got = self._wait(lambda: stamp_ns in self._plans, timeout_s)
            self._plans.clear()
            return got

    def wait_command(self, stamp_ns: int, timeout_s: float) -> ThrusterCommand | None:
        """The command answering the compass reading ``stamp_ns``, if it comes (see ``_wait``)."""
        with self._cond:
            self._wait(lambda: stamp_ns in self._cmds, timeout_s)
            return self._cmds.pop(stamp_ns, None)

    def take_late(self) -> list[ThrusterCommand]:
        """Commands that arrived after their wait gave up, oldest first."""
        with self._cond:
            late = [self._cmds[k] for k in sorted(self._cmds)]
            self._cmds.clear()
            return late

    def clock(self, ns: int) -> None:
        """Publish simulated time ``ns`` on ``/clock``."""
        self.clock_pub.publish(self._Clock(clock=self.stamp(ns)))

    def publish(self, topic: str, msg: Any) -> None:
        """Publish a contract message (RangeReading, HeadingReading, GroundTruth, ThrusterCommand)."""
        out = self._to_ros(topic, msg)
        out.header.stamp = self.stamp(msg.stamp_ns)
        self.pubs[topic].publish(out)
        self.published[topic] += 1

    def _to_ros(self, topic: str, msg: Any) -> Any:
        """The ROS message for a contract message on ``topic``, header stamp not yet set."""
        if topic in self.pubs and topic.startswith("/sonar/"):
            out = self._Range()
            out.header.frame_id = msg.probe
            out.radiation_type = self._Range.ULTRASOUND
            out.field_of_view = msg.field_of_view_rad
            out.min_range = msg.min_range_m
            out.max_range = msg.max_range_m
            out.range = msg.range_m
            return out
        # A uuv_msgs type: its payload fields are the dataclass's (uuvlab.onboard.messages).
        out = self.msgs[_UUV_TYPE[type(msg)]]()
        for name in payload_fields(type(msg)):
            value = getattr(msg, name)
            setattr(out, name, list(value) if isinstance(value, tuple) else value)  # genpy keeps arrays as lists
        return out

    def connections(self) -> dict[str, int]:
        """Subscribers per published topic, and publishers of the thruster subscription."""
        out = {t: p.get_num_connections() for t, p in self.pubs.items()}
        out[CLOCK_TOPIC] = self.clock_pub.get_num_connections()
        out[THRUSTER_TOPIC] = self.sub.get_num_connections()
        return out
