"""``uuvlab play LOG``: a recorded log's sensor inputs published into a live ROS 2 graph.

The player is an rclpy node (it reuses the simulated vehicle's ``Ros2IO``):
it publishes ``/clock`` (the log's time) and the inputs of the topic contract
(the four probes, the compass, the operator's target, transient_local), with
the stamps the log holds, in log-time order. Any node on the graph that takes
those topics (uuvlab's ``uuvlab-heading-node-ros2`` or the user's own) answers
on ``/heading/plan`` and ``/thrusters/command``.

- ``--rate R``: R times real time (wall pacing); ``--lockstep`` instead waits,
  after each compass reading, for the command stamped with it and, after each
  reading that completes a sonar frame, for that frame's plan (``--reply-timeout``
  wall seconds at a time), so the node under test consumes the inputs in the
  order they were recorded and its outputs are deterministic.
- ``--start/--end`` (seconds from the log's start) and ``--topics`` choose what
  is played.
- ``--record OUT`` records a rosbag2 (MCAP) of the inputs and the node's
  outputs (``uuvlab.live.ros2_recorder.Recorder``, in this process), which
  ``uuvlab replay OUT`` replays.
- Whatever the mode, the commands received are compared, by stamp, with the
  log's own: ``IDENTICAL`` when every command of a played compass reading came
  back bit for bit; with ``--check`` the exit status says so (1 at the first
  divergence, which is printed).

The player joins the graph of its environment (``ROS_DOMAIN_ID``); with
``--with-node`` it starts uuvlab's heading node itself, with the log's recorded
controller config (or ``--node-config FILE``), on a free isolated domain.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from uuvlab.logs.contract import RangeReading
from uuvlab.onboard import SonarFrameAssembler, ThrusterCommand
from uuvlab.onboard.messages import HeadingReading
from uuvlab.onboard.topics import COMPASS_TOPIC, SONAR_TOPICS, TARGET_TOPIC

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog

    from .ros2_io import Ros2IO


@dataclass(frozen=True)
class PlayEvent:
    """One input of the log: when it was logged, on which topic, and the contract message."""

    log_time_ns: int
    seq: int
    topic: str
    message: Any


@dataclass(frozen=True)
class Comparison:
    """The commands received against the log's own, by stamp."""

    expected: int
    received: int
    identical: int
    first_divergence_ns: int | None

    @property
    def verdict(self) -> str:
        """IDENTICAL when every expected command came back bit for bit, else DIVERGED."""
        return "IDENTICAL" if self.expected == self.identical and self.first_divergence_ns is None else "DIVERGED"


def _rows(table: Any) -> list[dict[str, Any]]:
    """A table's rows as dicts (the tables are small: one run's inputs)."""
    rows: list[dict[str, Any]] = table.to_dict("records")
    return rows


def events(log: MissionLog, start_s: float | None, end_s: float | None, topics: Sequence[str]) -> list[PlayEvent]:
    """The log's inputs on ``topics`` within [start_s, end_s) (seconds from its start), in log-time order."""

    def keep(t_s: float) -> bool:
        return (start_s is None or t_s >= start_s) and (end_s is None or t_s < end_s)

    out: list[PlayEvent] = []
    for r in _rows(log.ranges):
        topic = SONAR_TOPICS[str(r["probe"])]
        if topic in topics and keep(float(r["t_s"])):
            msg = RangeReading(
                int(r["stamp_ns"]),
                str(r["probe"]),
                float(r["range_m"]),
                float(r["min_range_m"]),
                float(r["max_range_m"]),
            )
            out.append(PlayEvent(int(r["log_time_ns"]), int(r["seq"]), topic, msg))
    for table, topic in ((log.heading, COMPASS_TOPIC), (log.target, TARGET_TOPIC)):
        if topic not in topics:
            continue
        for h in _rows(table):
            if keep(float(h["t_s"])) or (topic == TARGET_TOPIC and (start_s is None or float(h["t_s"]) < start_s)):
                # the target in force at --start is played too: it is the operator's standing order
                out.append(
                    PlayEvent(
                        int(h["log_time_ns"]),
                        int(h["seq"]),
                        topic,
                        HeadingReading(int(h["stamp_ns"]), float(h["heading_deg"])),
                    )
                )
    out.sort(key=lambda e: (e.log_time_ns, e.seq))
    return out


def compare(log: MissionLog, played: Sequence[PlayEvent], received: dict[int, ThrusterCommand]) -> Comparison:
    """The commands of the played compass readings, log's against received, by stamp (bit for bit)."""
    stamps = {e.message.stamp_ns for e in played if e.topic == COMPASS_TOPIC}
    expected = identical = 0
    first: int | None = None
    for row in _rows(log.thrusters):
        stamp = int(row["stamp_ns"])
        if stamp not in stamps:
            continue
        expected += 1
        got = received.get(stamp)
        thrust = (float(row["t1_n"]), float(row["t2_n"]), float(row["t3_n"]), float(row["t4_n"]))
        want = (thrust, float(row["scale"]), bool(row["saturated"]), bool(row["yaw_saturated"]))
        if got is not None and (got.thrust_n, got.scale, got.saturated, got.yaw_saturated) == want:
            identical += 1
        elif first is None:
            first = stamp
    return Comparison(expected, len(received), identical, first)


def play(
    io: Ros2IO,
    played: Sequence[PlayEvent],
    *,
    rate: float = 1.0,
    lockstep: bool = False,
    reply_timeout_s: float = 2.0,
    max_age_s: float = 0.5,
) -> dict[int, ThrusterCommand]:
    """Publish ``played`` through ``io`` (clock first, then the input); the commands received, by stamp.

    In lockstep the frame rule of the node (``SonarFrameAssembler`` with the
    log's ``max_age_s``) says which reading completes a frame, so the player
    waits for that frame's plan before it sends the next reading.
    """
    frames = SonarFrameAssembler(max_age_s)
    received: dict[int, ThrusterCommand] = {}
    if not played:
        return received
    t0_ns = played[0].log_time_ns
    wall0 = time.monotonic()
    for ev in played:
        if io.is_shutdown():
            break
        if not lockstep and rate > 0 and math.isfinite(rate):
            delay = wall0 + (ev.log_time_ns - t0_ns) / 1e9 / rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)  # wall pacing is what --rate asks for
        io.clock(ev.log_time_ns)
        io.publish(ev.topic, ev.message)
        if not lockstep:
            continue
        msg = ev.message
        if ev.topic == TARGET_TOPIC:
            # Held until the node's reader has it: a compass reading sent next then finds it
            # waiting, and the node takes a waiting target first (ros2_node's subscription order).
            io.wait_acked(TARGET_TOPIC, reply_timeout_s)
        elif ev.topic == COMPASS_TOPIC:
            cmd = io.wait_command(msg.stamp_ns, reply_timeout_s, patient=False)
            if cmd is not None:
                received[cmd.stamp_ns] = cmd
        else:
            frame = frames.add(msg.stamp_ns, msg.probe, msg.range_m, msg.min_range_m, msg.max_range_m)
            if frame is not None and io.plan_sub.get_publisher_count() > 0:
                # only a node that publishes plans is waited for (a user's node may publish none)
                io.wait_plan(frame.stamp_ns, reply_timeout_s, patient=False)
    return received


def collect_late(io: Ros2IO, received: dict[int, ThrusterCommand], expected: int, bound_s: float) -> None:
    """Commands still on their way (not lockstep): wait until ``expected`` came, or ``bound_s`` of quiet."""
    quiet_until = time.monotonic() + bound_s
    while len(received) < expected and time.monotonic() < quiet_until:
        late = io.take_late()
        for cmd in late:
            received[cmd.stamp_ns] = cmd
        if late:
            quiet_until = time.monotonic() + bound_s
        time.sleep(0.05)


def log_max_age_s(log: MissionLog) -> float:
    """The frame rule's ``max_age_s`` of the log's recorded config (the default without one)."""
    config = log.controller_config()
    from uuvlab.onboard import ControllerConfig

    return (config or ControllerConfig()).planner.max_age_s
