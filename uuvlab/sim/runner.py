"""The closed loop: world -> sensors -> the onboard controller -> thrusters -> world.

A discrete-event simulation in integer nanoseconds. Sensor samples are taken
from the true state at their stamps; each message reaches the node (and,
separately, the recorder) after a transport latency; the node is the real
``HeadingController``, called once per message exactly as the vehicle's
callbacks would (``on_range`` per probe reading, ``on_heading`` per compass
reading, ``on_target`` per target message); its thrust command acts on the
dynamics from the moment it is published (input arrival + compute latency)
until the next one. Between events the dynamics advance in fixed RK4 steps
(``internal_step_s``, cut at event times). The walls reflect sound, not the
vehicle: a run that leaves the tunnel is not stopped (ground truth shows it).

Randomness comes from one ``numpy.random.SeedSequence(seed)`` spawned into
independent streams per source, so the same scenario and seed give the same
records, and switching one disturbance on does not reshuffle the others.
"""

from __future__ import annotations

import heapq
import importlib.util
import math
import os
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from uuvlab.gcpause import no_gc
from uuvlab.logs.contract import ConfigText, GroundTruth, HeadingReading, Record
from uuvlab.onboard import PROBES, ControllerConfig, HeadingController, wrap180, wrap360
from uuvlab.onboard.topics import (
    COMPASS_TOPIC,
    CONFIG_TOPIC,
    CONTROL_TOPIC,
    GROUND_TRUTH_TOPIC,
    PLAN_TOPIC,
    SONAR_TOPICS,
    TARGET_TOPIC,
    THRUSTER_TOPIC,
)

from .fast import RangeMaker, WrenchOf
from .scenarios import Scenario
from .simcolumns import SimColumns, run_config_json, supports
from .tunnel import heading_unit
from .vehicle import VehicleState, dynamics

_NS = 1_000_000_000

# Event kinds, in the order they are handled when they fall on the same nanosecond:
# a thrust change first, then what the node consumes, then new sensor samples.
APPLY, CONSUME, TARGET, COMPASS, PROBE = range(5)


@dataclass(frozen=True, eq=False)
class SimRun:
    """The outcome of one simulated run.

    ``made``: the records, or the compiled engine's columns (``SimColumns``), from which
    ``records`` are built when first asked for (re-simulation builds its tables from the
    columns and never needs them).
    """

    scenario: Scenario
    config: ControllerConfig
    made: tuple[Record, ...] | SimColumns

    @cached_property
    def records(self) -> tuple[Record, ...]:
        """Every record the vehicle's recorder would store, in log-time order."""
        return self.made if isinstance(self.made, tuple) else self.made.records()

    @property
    def columns(self) -> SimColumns | None:
        """The run as columns when the compiled engine made it, else None."""
        return None if isinstance(self.made, tuple) else self.made

    def topic(self, name: str) -> list[Record]:
        """The records of one topic, in record order."""
        return [r for r in self.records if r.topic == name]


def to_ns(t_s: float) -> int:
    """Seconds -> integer nanoseconds, rounded."""
    return int(round(t_s * _NS))


class _Gusts:
    """First-order Gauss-Markov yaw moment, piecewise constant per internal step."""

    def __init__(self, std_nm: float, tau_s: float, step_s: float, rng: np.random.Generator) -> None:
        self._a = math.exp(-step_s / tau_s) if tau_s > 0 else 0.0
        self._b = std_nm * math.sqrt(1.0 - self._a * self._a)
        self._value = std_nm * rng.standard_normal()
        self._cell = 0
        self._rng = rng

    def at(self, cell: int) -> float:
        """The moment during internal step number ``cell`` (cells are visited in order)."""
        while self._cell < cell:
            self._value = self._a * self._value + self._b * self._rng.standard_normal()
            self._cell += 1
        return self._value


def simulate(
    scenario: Scenario,
    *,
    seed: int | None = None,
    duration_s: float | None = None,
    config: ControllerConfig | None = None,
) -> SimRun:
    """Run a scenario in closed loop and return every record the vehicle's recorder would store.

    ``config`` replaces the scenario's controller config (a what-if); the world and its noise
    streams stay those of the scenario and seed.
    """
    sc = scenario.with_options(seed=seed, duration_s=duration_s)
    if fast_engine() and supports(sc):
        from .fastloop import FastLoop

        loop = FastLoop(sc, config=config)
        return SimRun(sc, loop.config, loop.run())
    return ClosedLoop(sc, config=config).run()


def fast_engine() -> bool:
    """Whether the compiled engine (``fastloop``, numba) is there and not switched off.

    ``UUVLAB_SIM_ENGINE=python`` runs every scenario in ``ClosedLoop`` (the reference the
    tests compare the compiled engine with).
    """
    if os.environ.get("UUVLAB_SIM_ENGINE", "") == "python":
        return False
    return importlib.util.find_spec("numba") is not None


class ClosedLoop:
    """One run's mutable state (kept out of the frozen scenario) and its event loop.

    The loop owns the world, the sensors and the noise streams. How messages
    travel is the subclass seam: ``deliver`` (a sensor message leaves the
    vehicle for the node), ``record`` (the recorder stores a message) and
    ``publish_target``; events are queued with ``push(t_ns, kind, payload)``,
    ``kind`` one of ``APPLY``, ``CONSUME``, ``TARGET``, ``COMPASS``, ``PROBE``
    (the order they are handled in on the same nanosecond). ``simulate`` runs
    the node in-process; ``uuvlab.live.ros_vehicle`` overrides the seam to run
    it over ROS, with the same scenario giving the same physics and noise.
    """

    def __init__(self, sc: Scenario, *, config: ControllerConfig | None = None) -> None:
        self.sc = sc
        self.config = sc.controller_config() if config is None else config
        self.tunnel = sc.tunnel()
        self.ctl = HeadingController(self.config)
        streams = np.random.SeedSequence(sc.seed).spawn(6)
        self.rng_sonar, self.rng_drop, self.rng_compass, self.rng_gust, self.rng_node, self.rng_rec = (
            np.random.default_rng(s) for s in streams
        )
        self.gusts = _Gusts(sc.gust_std_nm, sc.gust_time_constant_s, sc.internal_step_s, self.rng_gust)
        self.t0 = sc.start_time_ns
        self.end_ns = to_ns(sc.duration_s)
        self.step_ns = to_ns(sc.internal_step_s)
        self.paper = sc.mode == "paper"
        hold = sc.paper_speed_mps if self.paper else math.nan
        self.hold = hold
        self.dynamics = dynamics(sc.vehicle)
        self.still_water = (
            sc.current_cross_mps == 0.0 and sc.current_along_mps == 0.0 and sc.current_variation_mps == 0.0
        )
        # One segment: every point's axis is the same, so it is worked out once and not per step.
        straight = len(self.tunnel.centreline) == 2
        self.straight_axis = heading_unit(self.tunnel.axis_heading_deg(0.0)) if straight else None
        x, y = self.tunnel.point_at(sc.start_station_m, sc.start_offset_m)
        surge = sc.paper_speed_mps if self.paper else sc.initial_surge_mps
        self.state = VehicleState(x, y, wrap360(sc.initial_heading_deg), surge, 0.0, 0.0)
        self.now_ns = 0  # simulation time, from the start
        self.wrench = (0.0, 0.0, 0.0)
        self.queue: list[tuple[int, int, int, Any]] = []
        self.seq = 0
        self.out: list[tuple[int, int, Record]] = []
        self.target = sc.target_heading_deg
        self.wrench_of = WrenchOf(self.config.allocator)
        self.transport_ns, self.compute_ns = to_ns(sc.transport_latency_s), to_ns(sc.compute_latency_s)
        self.range_maker = RangeMaker(sc.sonar.min_range_m, sc.sonar.max_range_m, sc.sonar.field_of_view_rad)

    # --- plumbing -------------------------------------------------------------------

    def push(self, t_ns: int, kind: int, payload: Any) -> None:
        """Queue an event; the sequence number keeps events of one instant and kind in push order."""
        self.seq += 1
        heapq.heappush(self.queue, (t_ns, kind, self.seq, payload))

    def record(self, topic: str, log_ns: int, message: Any) -> None:
        """Store a record; the running counter keeps ties in the order the node saw them."""
        self.out.append((log_ns, len(self.out), Record(topic, self.t0 + log_ns, message)))

    def latency(self, rng: np.random.Generator) -> int:
        """Transport latency of one message (ns), plus a jitter draw from ``rng`` when the scenario has one."""
        jitter = self.sc.recorder_jitter_s
        if jitter > 0:
            return to_ns(self.sc.transport_latency_s + rng.random() * jitter)
        return self.transport_ns  # to_ns(latency + 0.0), worked out once

    def output_delay(self) -> int:
        """Extra recorder delay of one node output (ns): a jitter draw, or 0 without jitter."""
        jitter = self.sc.recorder_jitter_s
        return to_ns(self.rng_rec.random() * jitter) if jitter > 0 else 0

    # --- the world ------------------------------------------------------------------

    def current_en(self) -> tuple[float, float]:
        """Water velocity (east, north) at the vehicle: cross and along the local axis."""
        return self.current_at(self.now_ns, self.state.x_m, self.state.y_m)

    def current_at(self, t_ns: int, x_m: float, y_m: float) -> tuple[float, float]:
        """Water velocity (east, north) at a time and place: cross and along the local axis."""
        if self.still_water:
            return (0.0, 0.0)
        sc = self.sc
        t_s = t_ns / _NS
        cross = sc.current_cross_mps + sc.current_variation_mps * math.sin(2.0 * math.pi * t_s / sc.current_period_s)
        if self.straight_axis is not None:
            ax, ay = self.straight_axis
        else:
            ax, ay = heading_unit(self.tunnel.locate((x_m, y_m)).axis_heading_deg)
        rx, ry = ay, -ax  # right of the axis
        return (cross * rx + sc.current_along_mps * ax, cross * ry + sc.current_along_mps * ay)

    def advance(self, to_ns: int) -> None:
        """Integrate the dynamics to ``to_ns``: fixed steps on a global grid, cut at events."""
        now = self.now_ns
        if now >= to_ns:
            return
        # The state lives in plain floats over the steps and becomes a VehicleState once at the end:
        # this loop runs a hundred times per simulated second.
        st = self.state
        x, y, hd, u, v, r = st.x_m, st.y_m, st.heading_deg, st.surge_mps, st.sway_mps, st.yaw_rate_rps
        step, gust, current_at = self.dynamics.step, self.gusts.at, self.current_at
        step_ns, hold, still = self.step_ns, self.hold, self.still_water
        fx, fy, n = self.wrench
        if self.sc.yaw_disturbance_nm:  # only when set, so that the runs without one keep every bit
            n += self.sc.yaw_disturbance_nm
        while now < to_ns:
            cell = now // step_ns
            stop = min(to_ns, (cell + 1) * step_ns)
            g = n + gust(cell)
            cx, cy = (0.0, 0.0) if still else current_at(now, x, y)
            x, y, hd, u, v, r = step(x, y, hd, u, v, r, (stop - now) / _NS, fx, fy, g, cx, cy, hold)
            now = stop
        self.now_ns = now
        self.state = VehicleState(x, y, hd, u, v, r)

    # --- the run --------------------------------------------------------------------

    def schedule_samples(self) -> None:
        """Queue every compass and probe sample and every scheduled target change of the run."""
        sc = self.sc
        period_c = 1.0 / sc.compass_rate_hz
        k = 0
        while to_ns(k * period_c) <= self.end_ns:
            self.push(to_ns(k * period_c), COMPASS, None)
            k += 1
        period_s = 1.0 / sc.sonar_rate_hz
        k = 0
        while True:
            frame_ns = to_ns(k * period_s)
            if frame_ns > self.end_ns:
                break
            for i, probe in enumerate(PROBES):
                # Probes fire in sequence so they do not hear each other's pings.
                t_ns = frame_ns + to_ns((i + 0.5) * period_s / 4.0)
                if t_ns <= self.end_ns:
                    self.push(t_ns, PROBE, probe)
            k += 1
        for t_s, heading in sc.target_changes:
            self.push(to_ns(t_s), TARGET, heading)

    def run(self) -> SimRun:
        """Run to the end with the node in-process; the records sorted by log time."""
        sc = self.sc
        self.record(CONFIG_TOPIC, 0, ConfigText(run_config_json(sc, self.config)))
        self.push(0, TARGET, sc.target_heading_deg)
        self.schedule_samples()
        # The loop makes hundreds of thousands of records and no reference cycles, so the cyclic
        # collector would only rescan the growing record list (about a tenth of an hour's run).
        with no_gc():
            self._loop()
        self.out.sort()  # (log time, running counter, record): the counter is unique, records never compared
        return SimRun(sc, self.config, tuple(r for _t, _i, r in self.out))

    def _loop(self) -> None:
        """Handle the queued events in order until none are left."""
        while self.queue:
            t_ns, kind, _seq, payload = heapq.heappop(self.queue)
            self.advance(t_ns)
            if kind == APPLY:
                self.wrench = self.wrench_of(payload.thrust_n)
            elif kind == TARGET:
                self.publish_target(t_ns, payload)
            elif kind == COMPASS:
                self.sample_compass(t_ns)
            elif kind == PROBE:
                self.sample_probe(t_ns, payload)
            else:
                self.consume(t_ns, payload)

    def publish_target(self, t_ns: int, heading_deg: float) -> None:
        """The operator sends a new target heading (a seam: the live vehicle publishes it on ROS)."""
        self.target = heading_deg
        msg = HeadingReading(self.t0 + t_ns, wrap360(heading_deg))
        # The operator's console publishes latched; the node takes it at once.
        self.push(t_ns, CONSUME, (TARGET_TOPIC, msg, t_ns))

    def sample_compass(self, t_ns: int) -> None:
        """Take a compass reading from the true state, send it, and record the ground truth beside it."""
        st = self.state
        stamp = self.t0 + t_ns
        msg = HeadingReading(stamp, self.sc.compass.measure(st.heading_deg, self.rng_compass))
        self.deliver(t_ns, COMPASS_TOPIC, msg)
        loc = self.tunnel.locate((st.x_m, st.y_m))
        truth = GroundTruth(
            stamp,
            st.x_m,
            st.y_m,
            st.heading_deg,
            loc.lateral_offset_m,
            loc.station_m,
            st.surge_mps,
            st.sway_mps,
            st.yaw_rate_dps,
        )
        self.record(GROUND_TRUTH_TOPIC, t_ns + self.transport_ns, truth)
        if self.sc.target_follows_axis and abs(wrap180(loc.axis_heading_deg - self.target)) > 0.5:
            self.push(t_ns, TARGET, loc.axis_heading_deg)

    def sample_probe(self, t_ns: int, probe: str) -> None:
        """Take one probe's reading from the true state and send it, unless the probe stays silent."""
        sonar = self.sc.sonar
        true_m = sonar.true_range_m(self.tunnel, self.state, probe)
        reported = sonar.measure(true_m, self.rng_sonar)
        if not sonar.publishes(probe, t_ns / _NS, self.rng_drop):
            return
        msg = self.range_maker.make(self.t0 + t_ns, probe, reported)
        self.deliver(t_ns, SONAR_TOPICS[probe], msg)

    def deliver(self, t_ns: int, topic: str, msg: Any) -> None:
        """Send a sensor message to the node and to the recorder, each after its own latency."""
        node_ns = t_ns + self.latency(self.rng_node)
        rec_ns = t_ns + self.latency(self.rng_rec) if self.sc.recorder_jitter_s > 0 else node_ns
        self.push(node_ns, CONSUME, (topic, msg, rec_ns))

    def consume(self, t_ns: int, payload: tuple[str, Any, int]) -> None:
        """The node's callback for one message (and the recorder storing that message)."""
        topic, msg, rec_ns = payload
        self.record(topic, rec_ns, msg)
        publish_ns = t_ns + self.compute_ns
        if topic == TARGET_TOPIC:
            self.ctl.on_target(msg.stamp_ns, msg.heading_deg)
        elif topic == COMPASS_TOPIC:
            result = self.ctl.on_heading(msg.stamp_ns, msg.heading_deg)
            if result is not None:
                control, cmd = result
                self.record(CONTROL_TOPIC, publish_ns + self.output_delay(), control)
                self.record(THRUSTER_TOPIC, publish_ns + self.output_delay(), cmd)
                self.push(publish_ns, APPLY, cmd)
        else:
            plan = self.ctl.on_range(msg.stamp_ns, msg.probe, msg.range_m, msg.min_range_m, msg.max_range_m)
            if plan is not None:
                self.record(PLAN_TOPIC, publish_ns + self.output_delay(), plan)
