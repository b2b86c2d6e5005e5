"""The simulated vehicle as a ROS 1 node: the world side of a live closed loop.

It publishes what the vehicle's sensors would (the four probes, the compass,
the operator's latched target, ``/sim/ground_truth``), subscribes to
``/thrusters/command``, steps the dynamics and owns simulated time: it
publishes ``/clock`` (latched), so the recorder stamps messages with
simulated time and the loop runs as fast as the node answers.

Lockstep: after each compass reading it waits (up to ``reply_timeout_s`` of
wall time) for the command stamped with that reading, and applies it
``transport_latency_s + compute_latency_s`` of simulated time later, the
latency the pure-Python runner models. So the physics match
``uuvlab.sim.runner.simulate``; what the transport changes is the order in
which the heading node consumes messages of different topics (its callbacks
run in their own threads) and the commands that miss the wall timeout.

Like the paper's STM32 drive board, it zeroes thrust when no command has
arrived for ``command_timeout_s`` of simulated time; each change of the
applied thrust is published on ``/sim/thrust_applied``. Faults for the
robustness tests: a compass silent over a window, probes silent over a
window (their readings are drawn, so the noise streams stay the
runner's, but not sent).

The sensor models, dynamics and random streams are the runner's own
(``uuvlab.sim.runner.ClosedLoop`` is subclassed through its transport seam): the same scenario and seed
draw the same noise. Runs under Debian's ``/usr/bin/python3`` with
``python3-rospy`` and ``python3-numpy``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from uuvlab.logs.contract import (
    COMPASS_TOPIC,
    GROUND_TRUTH_TOPIC,
    PLAN_TOPIC,
    SONAR_TOPICS,
    TARGET_TOPIC,
    THRUSTER_TOPIC,
    HeadingReading,
)
from uuvlab.onboard import PROBES, SonarFrameAssembler, ThrusterCommand, UuvlabError, topics, wrap360, wrench
from uuvlab.sim.errors import ScenarioError
from uuvlab.sim.runner import APPLY, COMPASS, CONSUME, PROBE, TARGET, ClosedLoop, to_ns
from uuvlab.sim.scenarios import Scenario, get_scenario

NODE_NAME = "uuvlab_vehicle"
CLOCK_TOPIC = "/clock"
APPLIED_TOPIC = topics.THRUST_APPLIED_TOPIC
_NS = 1_000_000_000


def parse_window(text: str, what: str) -> tuple[float, float]:
    """``"20:35"`` -> (20.0, 35.0) seconds of simulated time (``"20"``: to the end); ScenarioError when malformed."""
    start, sep, end = text.partition(":")
    try:
        lo, hi = float(start), float(end) if sep else math.inf
    except ValueError:
        raise ScenarioError(f"{what} {text!r}: expected START:END in seconds, e.g. 20:35") from None
    if not (0 <= lo < hi):
        raise ScenarioError(f"{what} {text!r}: need 0 <= START < END")
    return lo, hi


def parse_probe_silence(text: str) -> tuple[tuple[str, ...], tuple[float, float]]:
    """``"bow_left,stern_left@20:35"`` -> (("bow_left", "stern_left"), (20.0, 35.0))."""
    names, sep, window = text.partition("@")
    probes = tuple(p.strip() for p in names.split(",") if p.strip())
    if not sep or not probes:
        raise ScenarioError(f"--probe-silence {text!r}: expected PROBES@START:END, e.g. bow_left,stern_left@20:35")
    for p in probes:
        if p not in PROBES:
            raise ScenarioError(f"--probe-silence {text!r}: unknown probe {p!r}; expected {', '.join(PROBES)}")
    return probes, parse_window(window, "--probe-silence")


class _RosIO:
    """Publishers, the thruster subscription and the lockstep hand-off of commands."""

    def __init__(self, msgs: dict[str, Any]) -> None:
        import rospy
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import Range

        self.rospy = rospy
        self.msgs = msgs
        self._Range = Range
        self._Clock = Clock
        q = 1000  # nothing may be dropped: the recorder must see every message
        self.clock_pub = rospy.Publisher(CLOCK_TOPIC, Clock, queue_size=q, latch=True)
        self.pubs = {topic: rospy.Publisher(topic, Range, queue_size=q) for topic in SONAR_TOPICS.values()}
        self.pubs[COMPASS_TOPIC] = rospy.Publisher(COMPASS_TOPIC, msgs["Heading"], queue_size=q)
        self.pubs[TARGET_TOPIC] = rospy.Publisher(TARGET_TOPIC, msgs["Heading"], queue_size=q, latch=True)
        self.pubs[GROUND_TRUTH_TOPIC] = rospy.Publisher(GROUND_TRUTH_TOPIC, msgs["GroundTruth"], queue_size=q)
        self.pubs[APPLIED_TOPIC] = rospy.Publisher(APPLIED_TOPIC, msgs["ThrusterCommand"], queue_size=q)
        self.published: dict[str, int] = dict.fromkeys(self.pubs, 0)
        self._cond = threading.Condition()
        self._cmds: dict[int, ThrusterCommand] = {}
        self.received = 0
        self.sub = rospy.Subscriber(
            THRUSTER_TOPIC, msgs["ThrusterCommand"], self._on_command, queue_size=q, tcp_nodelay=True
        )
        self._plans: set = set()
        self.plans_received = 0
        self.plan_sub = rospy.Subscriber(PLAN_TOPIC, msgs["HeadingPlan"], self._on_plan, queue_size=q, tcp_nodelay=True)

    def stamp(self, ns: int) -> Any:
        return self.rospy.Time(ns // _NS, ns % _NS)

    def _on_command(self, msg: Any) -> None:
        stamp = int(msg.header.stamp.secs) * _NS + int(msg.header.stamp.nsecs)
        cmd = ThrusterCommand(tuple(msg.thrust_n), msg.scale, msg.saturated, msg.yaw_saturated, stamp)
        with self._cond:
            self.received += 1
            self._cmds[stamp] = cmd
            self._cond.notify_all()

    def _on_plan(self, msg: Any) -> None:
        stamp = int(msg.header.stamp.secs) * _NS + int(msg.header.stamp.nsecs)
        with self._cond:
            self.plans_received += 1
            self._plans.add(stamp)
            self._cond.notify_all()

    def wait_plan(self, stamp_ns: int, timeout_s: float) -> bool:
        """Whether the plan of the sonar frame stamped ``stamp_ns`` came within the wall timeout."""
        with self._cond:
            got = self._cond.wait_for(lambda: stamp_ns in self._plans, timeout_s)
            self._plans.clear()
            return bool(got)

    def wait_command(self, stamp_ns: int, timeout_s: float) -> ThrusterCommand | None:
        """The command answering the compass reading ``stamp_ns``, if it comes within the wall timeout."""
        with self._cond:
            self._cond.wait_for(lambda: stamp_ns in self._cmds, timeout_s)
            return self._cmds.pop(stamp_ns, None)

    def take_late(self) -> list[ThrusterCommand]:
        """Commands that arrived after their wait gave up, oldest first."""
        with self._cond:
            late = [self._cmds[k] for k in sorted(self._cmds)]
            self._cmds.clear()
            return late

    def clock(self, ns: int) -> None:
        self.clock_pub.publish(self._Clock(clock=self.stamp(ns)))

    def publish(self, topic: str, msg: Any) -> None:
        """Publish a contract message (RangeReading, HeadingReading, GroundTruth, ThrusterCommand)."""
        if topic in self.pubs and topic.startswith("/sonar/"):
            out = self._Range()
            out.header.frame_id = msg.probe
            out.radiation_type = self._Range.ULTRASOUND
            out.field_of_view = msg.field_of_view_rad
            out.min_range = msg.min_range_m
            out.max_range = msg.max_range_m
            out.range = msg.range_m
        elif topic in (COMPASS_TOPIC, TARGET_TOPIC):
            out = self.msgs["Heading"]()
            out.heading_deg = msg.heading_deg
        elif topic == GROUND_TRUTH_TOPIC:
            out = self.msgs["GroundTruth"]()
            for name in (
                "x_m",
                "y_m",
                "heading_deg",
                "lateral_offset_m",
                "station_m",
                "surge_mps",
                "sway_mps",
                "yaw_rate_dps",
            ):
                setattr(out, name, getattr(msg, name))
        else:
            out = self.msgs["ThrusterCommand"]()
            out.thrust_n = list(msg.thrust_n)
            out.scale = msg.scale
            out.saturated = msg.saturated
            out.yaw_saturated = msg.yaw_saturated
        out.header.stamp = self.stamp(msg.stamp_ns)
        self.pubs[topic].publish(out)
        self.published[topic] += 1

    def connections(self) -> dict[str, int]:
        """Subscribers per published topic, and publishers of the thruster subscription."""
        out = {t: p.get_num_connections() for t, p in self.pubs.items()}
        out[CLOCK_TOPIC] = self.clock_pub.get_num_connections()
        out[THRUSTER_TOPIC] = self.sub.get_num_connections()
        return out


class RosVehicle(ClosedLoop):
    """The runner's closed loop with the node replaced by ROS topics (see the module docstring)."""

    def __init__(
        self,
        sc: Scenario,
        io: _RosIO,
        *,
        command_timeout_s: float = 0.5,
        reply_timeout_s: float = 2.0,
        compass_silence: tuple[float, float] | None = None,
        probe_silences: Sequence[tuple[tuple[str, ...], tuple[float, float]]] = (),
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

    # --- the runner's hooks, rerouted to ROS ----------------------------------------

    def record(self, topic: str, log_ns: int, message: Any) -> None:
        # The recorder is a real one now; of the runner's own records only ground truth is ours to send.
        if topic == GROUND_TRUTH_TOPIC:
            self.io.publish(topic, message)

    def publish_target(self, t_ns: int, heading_deg: float) -> None:
        self.target = heading_deg
        self.io.publish(TARGET_TOPIC, HeadingReading(self.t0 + t_ns, wrap360(heading_deg)))

    def deliver(self, t_ns: int, topic: str, msg: Any) -> None:
        if self._silent(t_ns, topic, msg):
            return  # the reading was drawn (noise streams stay aligned) but never sent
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
        self.io.publish(APPLIED_TOPIC, replace(cmd, stamp_ns=self.t0 + t_ns))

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
            self.io.publish(APPLIED_TOPIC, ThrusterCommand((0.0, 0.0, 0.0, 0.0), 0.0, False, False, self.t0 + deadline))

    def start(self) -> None:
        """Sim time 0 on /clock and the operator's latched target: what late joiners must find."""
        self.io.clock(self.t0)
        self.publish_target(0, self.sc.target_heading_deg)

    def run_live(self) -> dict[str, Any]:
        """Run the scenario to its end on simulated time; returns a summary."""
        import heapq

        self.schedule_samples()
        is_shutdown = self.io.rospy.is_shutdown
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
        }


def _write_json(path: str, data: Any) -> None:
    """Whole or not at all: a temp name in the same folder, then os.replace."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=folder)
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        json.dump(data, fh, sort_keys=True, default=str)
    os.replace(tmp, path)


def _parse(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="uuvlab-vehicle-node", description="The simulated vehicle as a ROS 1 node.")
    p.add_argument("--scenario", required=True)
    p.add_argument("--seed", type=int)
    p.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    p.add_argument(
        "--command-timeout",
        type=float,
        default=0.5,
        help="zero thrust when no command for this many simulated seconds (default 0.5)",
    )
    p.add_argument(
        "--reply-timeout",
        type=float,
        default=2.0,
        help="wall seconds to wait for the command answering each compass reading (default 2)",
    )
    p.add_argument("--compass-silence", metavar="START:END", help="no compass readings over this window (s)")
    p.add_argument(
        "--probe-silence",
        metavar="PROBES@START:END",
        action="append",
        default=[],
        help="these probes (comma-separated) publish nothing over the window, e.g. bow_left,stern_left@20:40;"
        " repeatable",
    )
    p.add_argument(
        "--subscribers", type=int, default=1, help="wait until every sensor topic has this many subscribers (default 1)"
    )
    p.add_argument("--wait-param", help="then wait until this ROS parameter is true (set by uuvlab live-test)")
    p.add_argument("--start-timeout", type=float, default=60.0, help="wall seconds to wait for the others")
    p.add_argument("--summary", help="write the run's summary here (JSON) when done")
    return p.parse_args(list(argv))


def build_scenario(args: argparse.Namespace) -> tuple[Scenario, dict[str, Any]]:
    """The scenario with the command line's options, and the faults; ScenarioError when any is wrong."""
    sc = get_scenario(args.scenario).with_options(seed=args.seed, duration_s=args.duration)
    if not args.command_timeout > 0:
        raise ScenarioError("--command-timeout must be > 0")
    faults = {
        "compass_silence": parse_window(args.compass_silence, "--compass-silence") if args.compass_silence else None,
        "probe_silences": [parse_probe_silence(text) for text in args.probe_silence],
    }
    return sc, faults


def _wait_ready(io: _RosIO, args: argparse.Namespace) -> None:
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

    args = _parse(rospy.myargv(raw)[1:])
    try:
        sc, faults = build_scenario(args)
        msgs = message_classes()
        rospy.init_node(NODE_NAME, argv=raw, disable_rosout=False)
        io = _RosIO(msgs)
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
        _write_json(args.summary, summary)
    # Stay up until told to stop: the recorder is stopped first and must get every message we sent.
    rospy.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main())
