"""The recorder of a ROS 2 live run: an rclpy node writing a rosbag2 (MCAP storage) with rosbags.

There is no rosbag2_py on PyPI, so this node does what ``ros2 bag record
--use-sim-time -s mcap`` would for the run's topics: it subscribes to each one
(serialized, so the bytes stored are the CDR the publisher sent), stamps each
message with the latest ``/clock`` it has received, and writes it through
rosbags' rosbag2 writer (the ``ros2 bag`` layout: ``metadata.yaml`` beside the
``.mcap``, each topic's type with its RIHS01 hash and definition). SIGINT
closes the bag.

It tells the orchestrator what it has through a status file (``--status``,
JSON, rewritten when anything changed): ``matched`` (publishers per topic,
once every topic has one) and ``counts`` (messages received per topic), the
ROS 2 stand-in for the ROS 1 recorder's XML-RPC ``getBusInfo``/``getBusStats``.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from uuvlab.atomic import write_json_atomic
from uuvlab.onboard import topics

from .ros2_io import CLOCK_TOPIC, qos

NODE_NAME = "uuvlab_recorder"
_NS = 1_000_000_000
#: Topics latched by their publishers (transient_local): subscribed the same way, or nothing matches.
LATCHED = (topics.TARGET_TOPIC, topics.CONFIG_TOPIC)


def topic_types() -> dict[str, str]:
    """The ROS 2 type of each recorded topic."""
    out = dict.fromkeys(topics.SONAR_TOPICS.values(), "sensor_msgs/msg/Range")
    out.update(
        {
            topics.COMPASS_TOPIC: "uuv_msgs/msg/Heading",
            topics.TARGET_TOPIC: "uuv_msgs/msg/Heading",
            topics.PLAN_TOPIC: "uuv_msgs/msg/HeadingPlan",
            topics.CONTROL_TOPIC: "uuv_msgs/msg/YawControl",
            topics.THRUSTER_TOPIC: "uuv_msgs/msg/ThrusterCommand",
            topics.GROUND_TRUTH_TOPIC: "uuv_msgs/msg/GroundTruth",
            topics.CONFIG_TOPIC: "std_msgs/msg/String",
            topics.THRUST_APPLIED_TOPIC: "uuv_msgs/msg/ThrusterCommand",
        }
    )
    return out


def _typestore() -> Any:
    """Kilted's stock types (its sensor_msgs/Range has ``variance``) plus uuv_msgs."""
    from rosbags.typesys import Stores, get_typestore

    from uuvlab.logs.types import uuv_types

    store = get_typestore(Stores.ROS2_KILTED)
    store.register(uuv_types())
    return store


class Recorder:
    """The subscriptions, the bag writer and the status file."""

    def __init__(self, node: Any, out: Path, status: str, msgs: dict[str, Any]) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import Range
        from std_msgs.msg import String

        classes = {"sensor_msgs/msg/Range": Range, "std_msgs/msg/String": String}
        classes.update({f"uuv_msgs/msg/{k}": v for k, v in msgs.items()})
        store = _typestore()
        self.node = node
        self.status = status
        self._lock = threading.Lock()
        self.clock_ns = 0
        self.counts: dict[str, int] = {}
        self._written_status: object = None
        self.writer = Writer(out, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self._conns: dict[str, Any] = {}
        self._subs: list[Any] = [node.create_subscription(Clock, CLOCK_TOPIC, self._on_clock, qos(latched=True))]
        for topic, msgtype in topic_types().items():
            self._conns[topic] = self.writer.add_connection(topic, msgtype, typestore=store)
            self.counts[topic] = 0
            self._subs.append(
                node.create_subscription(
                    classes[msgtype], topic, self._callback(topic), qos(latched=topic in LATCHED), raw=True
                )
            )
        self._matched: dict[str, int] = {}
        self.timer = node.create_timer(0.1, self.write_status)

    def _on_clock(self, msg: Any) -> None:
        with self._lock:
            self.clock_ns = int(msg.clock.sec) * _NS + int(msg.clock.nanosec)

    def _callback(self, topic: str) -> Any:
        conn = self._conns[topic]

        def on_message(data: bytes) -> None:
            with self._lock:
                self.writer.write(conn, self.clock_ns, data)
                self.counts[topic] += 1

        return on_message

    def write_status(self) -> None:
        """Rewrite the status file when the counts or the matches changed."""
        matched = {s.topic_name: int(s.get_publisher_count()) for s in self._subs[1:]}
        with self._lock:
            state = {"matched": matched, "counts": dict(self.counts)}
        if state != self._written_status:
            write_json_atomic(self.status, state)
            self._written_status = state

    def close(self) -> None:
        """Close the bag (metadata.yaml is written then)."""
        with self._lock:
            self.writer.close()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python -m uuvlab.live.ros2_recorder --out BAG --status FILE``."""
    raw = list(sys.argv[1:] if argv is None else argv)
    cut = raw.index("--ros-args") if "--ros-args" in raw else len(raw)
    p = argparse.ArgumentParser(prog="uuvlab-recorder-ros2")
    p.add_argument("--out", required=True, help="the rosbag2 folder to write (must not exist)")
    p.add_argument("--status", required=True, help="the status file (JSON) the orchestrator reads")
    args = p.parse_args(raw[:cut])
    import rclpy
    import rclpy.signals
    from rclpy.executors import SingleThreadedExecutor

    from uuvlab.onboard.ros2_msgs import message_classes

    msgs = message_classes()
    rclpy.init(args=[sys.argv[0], *raw[cut:]], signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node(NODE_NAME)
    recorder = Recorder(node, Path(args.out), args.status, msgs)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda signum, frame: stop.set())
    signal.signal(signal.SIGTERM, lambda signum, frame: stop.set())
    spinner = threading.Thread(target=executor.spin, name="rclpy-executor", daemon=True)
    spinner.start()
    while not stop.wait(0.2):  # a bounded wait, so the signal handler's set() is seen promptly
        pass
    executor.shutdown(timeout_sec=5.0)
    spinner.join(timeout=5.0)  # a thread left in rclpy's wait at exit aborts the process
    recorder.close()
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
