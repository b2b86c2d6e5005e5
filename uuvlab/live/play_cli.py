"""The ``uuvlab play`` verb: the player node, optionally uuvlab's heading node beside it, and a recording.

``uuvlab.live.play`` is what is published and compared; this module is the
processes and the graph: the player joins its environment's ROS 2 graph, or,
with ``--with-node``, a free isolated one where it starts
``uuvlab.onboard.ros2_node`` itself (the log's recorded controller config, or
``--node-config``), stopped by PID when the play is done.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uuvlab.onboard.topics import CONTROL_TOPIC, INPUT_TOPICS, PLAN_TOPIC, THRUSTER_TOPIC

from .session import REPO_ROOT, LiveError

if TYPE_CHECKING:
    from .play import Comparison

# uuvlab/cli.py registers this verb on every start, also in a bare install (`uuvlab demo` needs
# nothing but the onboard package): .play (numpy, the log layer) is imported when the verb runs.


def _start_node(log: Any, node_config: str | None, work: str) -> subprocess.Popen[bytes]:
    """uuvlab's heading node on this process's graph, with the log's config (or ``node_config``)."""
    if node_config is None:
        config = log.controller_config()
        if config is None:
            raise LiveError("the log records no controller config: give --node-config FILE")
        node_config = os.path.join(work, "controller.json")
        with open(node_config, "w", encoding="utf-8") as fh:
            json.dump({"controller": config.to_dict()}, fh)
    argv = [sys.executable, "-m", "uuvlab.onboard.ros2_node", "--config", node_config]
    env = {**os.environ, "PYTHONPATH": REPO_ROOT + os.pathsep + os.environ.get("PYTHONPATH", "")}
    with open(os.path.join(work, "heading.log"), "wb") as log_file:  # the child keeps its own copy of the fd
        return subprocess.Popen(
            [*argv, "--ros-args", "-p", "use_sim_time:=true"], env=env, stdout=log_file, stderr=subprocess.STDOUT
        )


def _wait(what: str, ready: Any, bound_s: float, node: subprocess.Popen[bytes] | None) -> None:
    end = time.monotonic() + bound_s
    while not ready():
        if node is not None and node.poll() is not None:
            raise LiveError(f"{what}: the heading node exited with status {node.returncode}")
        if time.monotonic() > end:
            raise LiveError(f"{what}: gave up after {bound_s:g} s")
        time.sleep(0.05)


def _stop(node: subprocess.Popen[bytes] | None) -> None:
    """SIGINT to the heading node we started (SIGKILL if it outlives 10 s)."""
    if node is None:
        return
    node.send_signal(2)
    try:
        node.wait(timeout=10)
    except subprocess.TimeoutExpired:
        node.kill()
        node.wait()


def _cmd_play(args: argparse.Namespace) -> int:
    """Play the log; print what was sent and the comparison of the commands."""
    from uuvlab.logs import open_log

    from .play import events
    from .ros2_env import free_domain_id

    if args.ros != 2:
        raise LiveError("uuvlab play --ros 1 is not implemented yet: play into a ROS 2 graph (--ros 2)")
    log = open_log(args.log, args.topic_map)
    topics = tuple(args.topics.split(",")) if args.topics else INPUT_TOPICS
    unknown = [t for t in topics if t not in INPUT_TOPICS]
    if unknown:
        raise LiveError(f"--topics: {unknown} are not input topics ({', '.join(INPUT_TOPICS)})")
    if args.record and Path(args.record).exists():
        raise LiveError(f"{args.record} exists already; uuvlab never overwrites")
    played = events(log, args.start, args.end, topics)
    saved = dict(os.environ)  # the graph's variables are set for this play only (a caller may go on)
    try:
        if args.with_node:
            os.environ.update(ROS_DOMAIN_ID=str(free_domain_id()), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        with tempfile.TemporaryDirectory(prefix="uuvlab-play-") as work:
            os.environ.setdefault("ROS_LOG_DIR", os.path.join(work, "ros-log"))
            node = _start_node(log, args.node_config, work) if args.with_node else None
            try:
                cmp_ = _run(args, log, played, topics, work, node)
            finally:
                _stop(node)
    finally:
        os.environ.clear()
        os.environ.update(saved)
    print(
        f"{args.log}: played {len(played)} inputs ({'lockstep' if args.lockstep else f'rate {args.rate:g}'}); "
        f"commands: {cmp_.received} received, {cmp_.identical} of {cmp_.expected} identical to the log's: {cmp_.verdict}"
        + (
            f" (first divergence at stamp {cmp_.first_divergence_ns} ns)"
            if cmp_.first_divergence_ns is not None
            else ""
        )
        + (f"; recorded to {args.record}" if args.record else "")
    )
    return 1 if args.check and cmp_.verdict != "IDENTICAL" else 0


def _run(args: argparse.Namespace, log: Any, played: Any, topics: Any, work: str, node: Any) -> Comparison:
    from .play import collect_late, compare, log_max_age_s, play

    """The player node's life: join, wait for the node under test, play, record, compare."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from uuvlab.onboard.ros2_msgs import message_classes

    from .ros2_io import Ros2IO
    from .ros2_recorder import Recorder

    msgs = message_classes()
    context = rclpy.Context()
    rclpy.init(context=context)
    player = rclpy.create_node("uuvlab_player", context=context)
    io = Ros2IO(player, msgs)
    recorder = Recorder(player, Path(args.record), os.path.join(work, "status.json"), msgs) if args.record else None
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(player)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        own = 1 if recorder is not None else 0  # our recorder subscribes to every input too
        ready = lambda: all(io.connections()[t] > own for t in topics) and io.connections()[THRUSTER_TOPIC] > 0  # noqa: E731
        _wait("waiting for the node under test to subscribe and publish", ready, args.wait, node)
        received = play(
            io,
            played,
            rate=args.rate,
            lockstep=args.lockstep,
            reply_timeout_s=args.reply_timeout,
            max_age_s=log_max_age_s(log),
        )
        if not args.lockstep:
            expected = sum(1 for e in played if e.topic == "/compass/heading")
            collect_late(io, received, expected, args.reply_timeout)
        if recorder is not None:
            want = {
                **io.published,
                PLAN_TOPIC: io.plans_received,
                CONTROL_TOPIC: io.received,
                THRUSTER_TOPIC: io.received,
            }
            _wait(
                "the recording", lambda: all(recorder.counts.get(t, 0) >= n for t, n in want.items()), args.wait, None
            )
            recorder.close()
        return compare(log, played, received)
    finally:
        executor.shutdown(timeout_sec=5.0)
        spinner.join(timeout=5.0)
        player.destroy_node()
        context.try_shutdown()


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``play`` verb."""
    p = sub.add_parser(
        "play",
        help="publish a recorded log's inputs into a live ROS 2 graph (with /clock), optionally in lockstep",
        description="Publish the probes, compass and target of LOG (any format uuvlab reads) on the ROS 2 "
        "graph of the environment (ROS_DOMAIN_ID), with /clock on the log's time, and compare the "
        "commands the node under test answers with the log's own.",
    )
    p.add_argument("log", metavar="LOG")
    p.add_argument(
        "--ros", type=int, choices=(1, 2), default=2, help="ROS version of the graph (default 2; 1: not yet)"
    )
    p.add_argument(
        "--topic-map", type=Path, help="TOML topic map for logs with other topic names (uuvlab inspect --suggest-map)"
    )
    p.add_argument("--rate", type=float, default=1.0, help="times real time (default 1; ignored with --lockstep)")
    p.add_argument("--start", type=float, metavar="S", help="from this many seconds after the log's start")
    p.add_argument("--end", type=float, metavar="S", help="up to this many seconds after the log's start")
    p.add_argument("--topics", metavar="T,T", help=f"only these input topics (default: {','.join(INPUT_TOPICS)})")
    p.add_argument(
        "--lockstep", action="store_true", help="wait for the node's command (and plan) after each input that asks one"
    )
    p.add_argument(
        "--reply-timeout", type=float, default=2.0, metavar="S", help="wall seconds to wait for an answer (default 2)"
    )
    p.add_argument("--record", metavar="OUT", help="record inputs and the node's outputs to this rosbag2 folder (MCAP)")
    p.add_argument(
        "--with-node", action="store_true", help="start uuvlab's ROS 2 heading node on a free isolated graph"
    )
    p.add_argument("--node-config", metavar="FILE", help="with --with-node: its controller config (default: the log's)")
    p.add_argument(
        "--wait", type=float, default=120.0, metavar="S", help="wall seconds to wait for the node under test"
    )
    p.add_argument("--check", action="store_true", help="exit 1 unless the commands are IDENTICAL to the log's")
    p.set_defaults(handler=_cmd_play)
