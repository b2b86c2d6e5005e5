"""The simulated vehicle as a ROS 2 node: ``ros_vehicle.RosVehicle`` on rclpy (``Ros2IO``).

The same closed loop, lockstep, watchdog and faults as the ROS 1 vehicle (its
module docstring says what they are); only the transport differs. It starts
when every sensor topic has its subscribers and the heading node publishes
commands, and once the file named by ``--go-file`` exists (``uuvlab live-test
--ros 2`` creates it when the recorder hears every topic): ROS 2 has no master
to hold a start parameter. Runs on the venv's Python with the ``[ros2]`` extra.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import time
from collections.abc import Sequence
from typing import Any

from uuvlab.atomic import write_json_atomic
from uuvlab.errors import UuvlabError
from uuvlab.onboard.topics import COMPASS_TOPIC, SONAR_TOPICS, TARGET_TOPIC, THRUSTER_TOPIC

from .ros2_io import Ros2IO
from .ros_vehicle import NODE_NAME, RosVehicle
from .vehicle_args import build_scenario, parse_args


def _wait_ready(io: Ros2IO, args: argparse.Namespace, go_file: str | None) -> None:
    """Block until every subscriber is there and the go file exists (UuvlabError past the timeout)."""
    need = {
        **dict.fromkeys(SONAR_TOPICS.values(), args.subscribers),
        COMPASS_TOPIC: args.subscribers,
        TARGET_TOPIC: args.subscribers,
        THRUSTER_TOPIC: 1,
    }
    deadline = time.monotonic() + args.start_timeout
    while not io.is_shutdown():
        have = io.connections()
        short = {t: have[t] for t, n in need.items() if have[t] < n}
        go = go_file is None or os.path.exists(go_file)
        if not short and go:
            return
        if time.monotonic() > deadline:
            raise UuvlabError(
                f"the others did not connect within {args.start_timeout:g} s "
                f"(connections short: {short or 'none'}, go file there: {go})"
            )
        time.sleep(0.05)  # wall time: simulated time is ours and stands still until we start
    raise UuvlabError("shut down before the run started")


def _split(argv: Sequence[str]) -> tuple[str | None, list[str]]:
    """``--go-file PATH`` out of the vehicle's arguments (the rest are ``vehicle_args``')."""
    rest = list(argv)
    if "--go-file" in rest:
        i = rest.index("--go-file")
        path = rest[i + 1]
        del rest[i : i + 2]
        return path, rest
    return None, rest


def _start_node(
    ros_args: list[str], msgs: dict[str, Any]
) -> tuple[Any, Ros2IO, Any, threading.Thread, threading.Event]:
    """The rclpy node, its IO, its executor spinning on a thread, and the stop event the signals set.

    Our own SIGINT/SIGTERM handling (not rclpy's): the loop must stop between two
    events, and the node stay up after the run until the recorder has every message.
    """
    import rclpy
    import rclpy.signals
    from rclpy.executors import SingleThreadedExecutor

    rclpy.init(args=[sys.argv[0], *ros_args], signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node(NODE_NAME)
    io = Ros2IO(node, msgs)
    stop = threading.Event()

    def on_signal(signum: int, frame: Any) -> None:
        stop.set()
        io.shut_down()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, name="rclpy-executor", daemon=True)
    spinner.start()
    return node, io, executor, spinner, stop


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python -m uuvlab.live.ros2_vehicle --scenario NAME [--go-file PATH] ...``."""
    raw = list(sys.argv[1:] if argv is None else argv)
    cut = raw.index("--ros-args") if "--ros-args" in raw else len(raw)
    go_file, own = _split(raw[:cut])
    args = parse_args(own)
    import rclpy

    from uuvlab.onboard.ros2_msgs import message_classes

    try:
        sc, faults = build_scenario(args)
        msgs = message_classes()
    except UuvlabError as err:
        print(f"uuvlab-vehicle-node-ros2: error: {err}", file=sys.stderr)
        return 2
    node, io, executor, spinner, stop = _start_node(raw[cut:], msgs)
    code = 0
    try:
        vehicle = RosVehicle(
            sc, io, command_timeout_s=args.command_timeout, reply_timeout_s=args.reply_timeout, **faults
        )
        vehicle.start()
        _wait_ready(io, args, go_file)
        wall0 = time.monotonic()
        summary = vehicle.run_live()
        summary["wall_s"] = time.monotonic() - wall0
        node.get_logger().info(
            f"vehicle: {sc.duration_s:g} s simulated in {summary['wall_s']:.2f} s wall, {io.received} commands "
            f"({vehicle.missed} missed, {vehicle.late} late)"
        )
        if args.summary:
            write_json_atomic(args.summary, summary)
        while not stop.wait(0.2):  # until told to stop: the recorder is stopped first and must get every message
            pass
    except UuvlabError as err:
        print(f"uuvlab-vehicle-node-ros2: error: {err}", file=sys.stderr)
        code = 2
    finally:
        executor.shutdown(timeout_sec=5.0)
        spinner.join(timeout=5.0)  # a thread left in rclpy's wait at exit aborts the process
        node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
