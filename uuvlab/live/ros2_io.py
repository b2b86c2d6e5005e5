"""The simulated vehicle's side of ROS 2: ``RosIO``'s twin on rclpy.

The same hand-off as ROS 1 (``uuvlab.live.ros_io``): the vehicle publishes the
sensors, waits for the heading node's answer to each compass reading (its
command) and to each sonar frame (its plan), and moves simulated time on.
rclpy's callbacks run on an executor thread of this node; the vehicle's loop
waits on a condition they notify. Every topic the vehicle publishes is
``reliable`` with a deep keep-last history, so the recorder (reliable) gets
every message; the heading node subscribes to the sensors ``best_effort``, which
a reliable publisher serves. ``/clock`` and the target are ``transient_local``:
a late joiner finds the current time and target.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

from uuvlab.onboard import ThrusterCommand
from uuvlab.onboard.messages import UUV_MSGS
from uuvlab.onboard.ros2_node import fill, stamp_ns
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
_DEPTH = 1000  # nothing may be dropped: the recorder must see every message

_UUV_TYPE: dict[type, str] = {cls: name for name, cls in UUV_MSGS.items()}


def qos(latched: bool = False) -> Any:
    """Reliable keep-last, transient_local when ``latched`` (the vehicle's and the recorder's QoS)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1 if latched else _DEPTH,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


class Ros2IO:
    """Publishers, the thruster and plan subscriptions, and the lockstep hand-off (rclpy)."""

    def __init__(self, node: Any, msgs: dict[str, Any]) -> None:
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import Range

        self.node = node
        self.msgs = msgs
        self._Range = Range
        self._Clock = Clock
        self.clock_pub = node.create_publisher(Clock, CLOCK_TOPIC, qos(latched=True))
        self.pubs: dict[str, Any] = {t: node.create_publisher(Range, t, qos()) for t in SONAR_TOPICS.values()}
        self.pubs[COMPASS_TOPIC] = node.create_publisher(msgs["Heading"], COMPASS_TOPIC, qos())
        self.pubs[TARGET_TOPIC] = node.create_publisher(msgs["Heading"], TARGET_TOPIC, qos(latched=True))
        self.pubs[GROUND_TRUTH_TOPIC] = node.create_publisher(msgs["GroundTruth"], GROUND_TRUTH_TOPIC, qos())
        self.pubs[THRUST_APPLIED_TOPIC] = node.create_publisher(msgs["ThrusterCommand"], THRUST_APPLIED_TOPIC, qos())
        self.published: dict[str, int] = dict.fromkeys(self.pubs, 0)
        self._cond = threading.Condition()
        self._cmds: dict[int, ThrusterCommand] = {}
        self.received = 0
        self._plans: set[int] = set()
        self.plans_received = 0
        self._shutdown = threading.Event()
        self.sub = node.create_subscription(msgs["ThrusterCommand"], THRUSTER_TOPIC, self._on_command, qos())
        self.plan_sub = node.create_subscription(msgs["HeadingPlan"], PLAN_TOPIC, self._on_plan, qos())

    def shut_down(self) -> None:
        """Stop the loop (called from the signal handler) and wake any wait."""
        self._shutdown.set()
        with self._cond:
            self._cond.notify_all()

    def is_shutdown(self) -> bool:
        """Whether the node was told to stop."""
        return self._shutdown.is_set()

    def _on_command(self, msg: Any) -> None:
        stamp = stamp_ns(msg)
        t1, t2, t3, t4 = (float(x) for x in msg.thrust_n)
        cmd = ThrusterCommand((t1, t2, t3, t4), msg.scale, msg.saturated, msg.yaw_saturated, stamp)
        with self._cond:
            self.received += 1
            self._cmds[stamp] = cmd
            self._cond.notify_all()

    def _on_plan(self, msg: Any) -> None:
        with self._cond:
            self.plans_received += 1
            self._plans.add(stamp_ns(msg))
            self._cond.notify_all()

    def _wait(self, ready: Callable[[], bool], timeout_s: float, patient: bool = True) -> bool:
        """Wait (holding ``_cond``) until ``ready()``: ``timeout_s`` at a time and, if ``patient``, on
        while the heading node is still on the graph (``ros_io.RosIO._wait``: a loaded machine makes
        it slow, not gone). The player is not patient: a best_effort reading can be lost."""
        while not self._cond.wait_for(lambda: ready() or self.is_shutdown(), timeout_s):
            if not patient or timeout_s <= 0 or self.sub.get_publisher_count() == 0:
                return False
        return ready()

    def wait_plan(self, stamp_ns: int, timeout_s: float, patient: bool = True) -> bool:
        """Whether the plan of the sonar frame stamped ``stamp_ns`` came."""
        with self._cond:
            got = self._wait(lambda: stamp_ns in self._plans, timeout_s, patient)
            self._plans.clear()
            return got

    def wait_command(self, stamp_ns: int, timeout_s: float, patient: bool = True) -> ThrusterCommand | None:
        """The command answering the compass reading ``stamp_ns``, if it comes."""
        with self._cond:
            self._wait(lambda: stamp_ns in self._cmds, timeout_s, patient)
            return self._cmds.pop(stamp_ns, None)

    def take_late(self) -> list[ThrusterCommand]:
        """Commands that arrived after their wait gave up, oldest first."""
        with self._cond:
            late = [self._cmds[k] for k in sorted(self._cmds)]
            self._cmds.clear()
            return late

    def clock(self, ns: int) -> None:
        """Publish simulated time ``ns`` on ``/clock``."""
        msg = self._Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(ns, _NS)
        self.clock_pub.publish(msg)

    def publish(self, topic: str, msg: Any) -> None:
        """Publish a contract message (RangeReading, HeadingReading, GroundTruth, ThrusterCommand)."""
        if topic.startswith("/sonar/"):
            out = self._Range()
            out.header.frame_id = msg.probe
            out.radiation_type = self._Range.ULTRASOUND
            out.field_of_view = float(msg.field_of_view_rad)
            out.min_range = float(msg.min_range_m)
            out.max_range = float(msg.max_range_m)
            out.range = float(msg.range_m)
            out.header.stamp.sec, out.header.stamp.nanosec = divmod(msg.stamp_ns, _NS)
        else:
            out = fill(self.msgs[_UUV_TYPE[type(msg)]](), msg.stamp_ns, msg)
        self.pubs[topic].publish(out)
        self.published[topic] += 1

    def wait_acked(self, topic: str, timeout_s: float) -> bool:
        """Whether every reliable subscriber of ``topic`` acknowledged what was published (within ``timeout_s``)."""
        from rclpy.duration import Duration

        return bool(self.pubs[topic].wait_for_all_acked(Duration(nanoseconds=int(timeout_s * 1e9))))

    def connections(self) -> dict[str, int]:
        """Subscribers per published topic, and publishers of the thruster subscription."""
        out = {t: int(p.get_subscription_count()) for t, p in self.pubs.items()}
        out[CLOCK_TOPIC] = int(self.clock_pub.get_subscription_count())
        out[THRUSTER_TOPIC] = int(self.sub.get_publisher_count())
        return out
