"""The simulated vehicle as a ROS 1 node: the world side of a live closed loop.

It publishes what the vehicle's sensors would (the four probes, the compass,
the operator's latched target, ``/sim/ground_truth``), subscribes to
``/thrusters/command``, steps the dynamics and owns simulated time: it
publishes ``/clock`` (latched), so the recorder stamps messages with
simulated time and the loop runs as fast as the node answers.

Lockstep: after each compass reading it waits for the command stamped with
that reading (``reply_timeout_s`` of wall time at a time, and on while the
heading node is still connected: a loaded machine is slow, not a lost node),
and applies it ``transport_latency_s + compute_latency_s`` of simulated time
later, the latency the pure-Python runner models. So the physics match
``uuvlab.sim.runner.simulate``; what the transport changes is the order in
which the heading node consumes messages of different topics (its callbacks
run in their own threads), which the node records (DESIGN 6), and the
commands of a node that disconnected.

Like the paper's STM32 drive board, it zeroes thrust when no command has
arrived for ``command_timeout_s`` of simulated time; each change of the
applied thrust is published on ``/sim/thrust_applied``. Faults for the
robustness tests: a compass silent over a window, probes silent over a
window (their readings are drawn, so the noise streams stay the
runner's, but not sent).

The sensor models, dynamics and random streams are the runner's own
(``uuvlab.sim.runner.ClosedLoop`` is subclassed through its transport seam): the same scenario and seed
draw the same noise. Runs under Debian's ``/usr/bin/python3`` with
``python3-rospy`` and ``python3-numpy``. Its command line is
``uuvlab.live.vehicle_args``; its publishers and subscriptions ``uuvlab.live.ros_io``.
"""

from __future__ import annotations

import argparse
import heapq
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any, Protocol

from uuvlab.atomic import write_json_atomic
from uuvlab.errors import UuvlabError
from uuvlab.logs.contract import HeadingReading
from uuvlab.onboard import SonarFrameAssembler, ThrusterCommand, wrap360, wrench
from uuvlab.onboard.topics import (
    COMPASS_TOPIC,
    GROUND_TRUTH_TOPIC,
    SONAR_TOPICS,
    TARGET_TOPIC,
    THRUST_APPLIED_TOPIC,
    THRUSTER_TOPIC,
)
from uuvlab.sim.runner import APPLY, COMPASS, CONSUME, PROBE, TARGET, ClosedLoop, to_ns
from uuvlab.sim.scenarios import Scenario

from .ros_io import RosIO
from .vehicle_args import ProbeSilence, Window, build_scenario, parse_args

NODE_NAME = "uuvlab_vehicle"
_NS = 1_000_000_000


class VehicleIO(Protocol):
    """What the loop needs of its transport: ``ros_io.RosIO`` (ROS 1) or ``ros2_io.Ros2IO`` (ROS 2)."""

    published: dict[str, int]
    received: int
    plans_received: int

    def publish(self, topic: str, msg: Any) -> None:
        """Publish a contract message on ``topic``."""

    def clock(self, ns: int) -> None:
        """Publish simulated time."""

    def wait_plan(self, stamp_ns: int, timeout_s: float) -> bool:
        """Whether the plan of the frame stamped ``stamp_ns`` came."""

    def wait_command(self, stamp_ns: int, timeout_s: float) -> ThrusterCommand | None:
        """The command answering the compass reading ``stamp_ns``, if it comes."""

    def take_late(self) -> list[ThrusterCommand]:
        """Commands that arrived after their wait gave up."""

    def is_shutdown(self) -> bool:
        """Whether the node is being stopped."""


class RosVehicle(ClosedLoop):
    """The runner's closed loop with the node replaced by ROS topics (see the module docstring)."""

    def __init__(
        self,
        sc: Scenario,
        io: VehicleIO,
        *,
        command_timeout_s: float = 0.5,
        reply_timeout_s: float = 2.0,
        compass_silence: Window | None = None,
        probe_silences: Sequence[ProbeSilence] = (),
    ) -> None:
        super().__init__(sc)
        self.io = io
        self.command_timeout_ns = to_ns(command_timeout_s)
        self.reply_timeout_s = reply_timeout_s
        self.compass_silence = compass_silence
        self.probe_silences = tuple(probe_silences)
        self.apply_delay_ns = to_ns(sc.transport_latency_s + sc.compute_latency_s)
        self.consume_delay_ns = to_ns(sc.transport_latency_s)
        self.last_command_ns: int | None = None
        self.zeroed_at_ns: list[int] = []
        self.missed = 0
        self.unanswered = 0
        self.plans_missed = 0
        # The node's own frame rule, fed what we publish in the order we publish it: it says
        # which reading completes a frame, so we wait for that plan before sending the next frame.
        self.frames = SonarFrameAssembler(self.config.planner.max_age_s)
        self.late = 0
        self.latencies_s: list[float] = []

    # --- the runner's hooks, rerouted to ROS ----------------------------------------

    def record(self, topic: str, log_ns: int, message: Any) -> None:
        """Publish ground truth; the real recorder stores everything else from the topics themselves."""
        if topic == GROUND_TRUTH_TOPIC:
            self.io.publish(topic, message)

    def publish_target(self, t_ns: int, heading_deg: float) -> None:
        """Publish the operator's target (latched) on ROS."""
        self.target = heading_deg
        self.io.publish(TARGET_TOPIC, HeadingReading(self.t0 + t_ns, wrap360(heading_deg)))

    def deliver(self, t_ns: int, topic: str, msg: Any) -> None:
        """Publish a sensor message, then wait (lockstep) for the node's answer to it, if it asks one."""
        if self._silent(t_ns, topic, msg):
            return  # the reading was drawn (noise streams stay aligned) but never sent
        sent_s = time.perf_counter()
        self.io.publish(topic, msg)
        # The runner cuts its RK4 steps where the node consumes a message; cut at the same
        # instants (a no-op event), so the same commands give the same path to the last bit.
        self.push(t_ns + self.consume_delay_ns, CONSUME, None)
        if topic != COMPASS_TOPIC:
            frame = self.frames.add(msg.stamp_ns, msg.probe, msg.range_m, msg.min_range_m, msg.max_range_m)
            if frame is not None:
                if self.io.wait_plan(frame.stamp_ns, self._wait_s()):
                    self.unanswered = 0
                else:
                    self.plans_missed += 1
                    self.unanswered += 1
        else:
            cmd = self.io.wait_command(msg.stamp_ns, self._wait_s())
            if cmd is None:
                self.missed += 1
                self.unanswered += 1
            else:
                # wall time from publishing the reading to holding its command: the node's latency
                # with the transport both ways (a measurement only: nothing is decided by it)
                self.latencies_s.append(time.perf_counter() - sent_s)
                self.unanswered = 0
                self.push(t_ns + self.apply_delay_ns, APPLY, cmd)

    def _wait_s(self) -> float:
        # After a few unanswered messages the node is taken for gone: stop waiting (the
        # watchdog zeroes thrust) until an answer shows it is back.
        return self.reply_timeout_s if self.unanswered < 3 else 0.0

    def _silent(self, t_ns: int, topic: str, msg: Any) -> bool:
        t_s = t_ns / _NS
        if topic == COMPASS_TOPIC:
            w = self.compass_silence
            return w is not None and w[0] <= t_s < w[1]
        return any(msg.probe in probes and lo <= t_s < hi for probes, (lo, hi) in self.probe_silences)

    # --- the loop -------------------------------------------------------------------

    def _apply(self, t_ns: int, cmd: ThrusterCommand) -> None:
        self.wrench = wrench(cmd.thrust_n, self.config.allocator)
        self.last_command_ns = t_ns
        self.io.publish(THRUST_APPLIED_TOPIC, replace(cmd, stamp_ns=self.t0 + t_ns))

    def _watchdog(self, until_ns: int) -> None:
        """Zero thrust at the moment the last command becomes too old, if that is before ``until_ns``."""
        last = self.last_command_ns
        if last is None or self.wrench == (0.0, 0.0, 0.0):
            return
        deadline = last + self.command_timeout_ns
        if deadline < until_ns:
            self.advance(deadline)
            self.io.clock(self.t0 + deadline)
            self.wrench = (0.0, 0.0, 0.0)
            self.zeroed_at_ns.append(deadline)
            self.io.publish(
                THRUST_APPLIED_TOPIC, ThrusterCommand((0.0, 0.0, 0.0, 0.0), 0.0, False, False, self.t0 + deadline)
            )

    def start(self) -> None:
        """Sim time 0 on /clock and the operator's latched target: what late joiners must find."""
        self.io.clock(self.t0)
        self.publish_target(0, self.sc.target_heading_deg)

    def run_live(self) -> dict[str, Any]:
        """Run the scenario to its end on simulated time; returns a summary."""
        self.schedule_samples()
        is_shutdown = self.io.is_shutdown
        interrupted = False
        while self.queue:
            if is_shutdown():
                interrupted = True  # SIGINT/SIGTERM mid-run: stop at once, the orchestrator is tearing down
                break
            t_ns, kind, _seq, payload = heapq.heappop(self.queue)
            for cmd in self.io.take_late():
                # Answered after its wait gave up: applied now, as a late packet would be.
                self.late += 1
                self.unanswered = 0
                self._apply(self.now_ns, cmd)
            self._watchdog(t_ns)
            self.advance(t_ns)
            self.io.clock(self.t0 + t_ns)
            if kind == APPLY:
                self._apply(t_ns, payload)
                continue
            self._watchdog(t_ns + 1)
            if kind == TARGET:
                self.publish_target(t_ns, payload)
            elif kind == COMPASS:
                self.sample_compass(t_ns)
            elif kind == PROBE:
                self.sample_probe(t_ns, payload)
        return {
            "scenario": self.sc.name,
            "seed": self.sc.seed,
            "duration_s": self.sc.duration_s,
            "interrupted": interrupted,
            "simulated_s": self.now_ns / _NS,
            "start_ns": self.t0,
            "published": dict(self.io.published),
            "commands_received": self.io.received,
            "commands_missed": self.missed,
            "commands_late": self.late,
            "plans_received": self.io.plans_received,
            "plans_missed": self.plans_missed,
            "thrust_zeroed_s": [z / _NS for z in self.zeroed_at_ns],
            "command_timeout_s": self.command_timeout_ns / _NS,
            "compass_silence_s": None if self.compass_silence is None else list(self.compass_silence),
            "probe_silences": [[list(p), list(w)] for p, w in self.probe_silences],
            "command_latency_s": latency_summary(self.latencies_s),
        }


def latency_summary(latencies_s: Sequence[float]) -> dict[str, float | int]:
    """p50, p99 and max of the compass-in -> command-out latencies (nearest-rank percentiles), and their count."""
    ordered = sorted(latencies_s)
    if not ordered:
        return {"n": 0}

    def rank(q: float) -> float:
        return ordered[min(len(ordered) - 1, max(0, math.ceil(q * len(ordered)) - 1))]

    return {"n": len(ordered), "p50": rank(0.50), "p99": rank(0.99), "max": ordered[-1]}


def _wait_ready(io: RosIO, args: argparse.Namespace) -> None:
    """Block until every subscriber and the start parameter are there (UuvlabError past the timeout)."""
    rospy = io.rospy
    need = {
        **dict.fromkeys(SONAR_TOPICS.values(), args.subscribers),
        COMPASS_TOPIC: args.subscribers,
        TARGET_TOPIC: args.subscribers,
        THRUSTER_TOPIC: 1,
    }
    deadline = time.monotonic() + args.start_timeout
    while not rospy.is_shutdown():
        have = io.connections()
        short = {t: have[t] for t, n in need.items() if have[t] < n}
        go = not args.wait_param or bool(rospy.get_param(args.wait_param, False))
        if not short and go:
            return
        if time.monotonic() > deadline:
            raise UuvlabError(
                f"the others did not connect within {args.start_timeout:g} s "
                f"(connections short: {short or 'none'}, start parameter set: {go})"
            )
        time.sleep(0.05)  # wall time: simulated time is ours and stands still until we start
    raise UuvlabError("shut down before the run started")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python3 -m uuvlab.live.ros_vehicle --scenario NAME``."""
    raw = list(sys.argv if argv is None else [sys.argv[0], *argv])
    import rospy

    from uuvlab.onboard.ros1_node import message_classes

    args = parse_args(rospy.myargv(raw)[1:])
    try:
        sc, faults = build_scenario(args)
        msgs = message_classes()
        rospy.init_node(NODE_NAME, argv=raw, disable_rosout=False)
        io = RosIO(msgs)
        vehicle = RosVehicle(
            sc, io, command_timeout_s=args.command_timeout, reply_timeout_s=args.reply_timeout, **faults
        )
        vehicle.start()
        _wait_ready(io, args)
        wall0 = time.monotonic()
        summary = vehicle.run_live()
    except UuvlabError as err:
        print(f"uuvlab-vehicle-node: error: {err}", file=sys.stderr)
        return 2
    summary["wall_s"] = time.monotonic() - wall0
    rospy.loginfo(
        "vehicle: %g s simulated in %.2f s wall, %d commands (%d missed, %d late)",
        sc.duration_s,
        summary["wall_s"],
        io.received,
        vehicle.missed,
        vehicle.late,
    )
    if args.summary:
        write_json_atomic(args.summary, summary)
    # Stay up until told to stop: the recorder is stopped first and must get every message we sent.
    rospy.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main())
