"""A run of ``uuvlab.sim.fastloop`` as columns, and the records ``ClosedLoop`` would have made.

Records are ordered as the recorder stores them: by log time, ties in the order the
simulator made them (``ClosedLoop.record``'s running counter). Here that order is a
key, ``4 x event position + n`` for the n-th record made while handling the event, so
sorting two integer arrays gives the order without making a record per message.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from uuvlab.gcpause import no_gc
from uuvlab.logs.contract import ConfigText, GroundTruth, HeadingReading, Record
from uuvlab.onboard import PROBES, ControllerConfig, __version__
from uuvlab.onboard.messages import HeadingPlan, ThrusterCommand, YawControl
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

from .fast import RangeMaker
from .scenarios import Scenario

#: consume kinds (``fastloop``'s queue kinds of the messages the node reads)
TARGET_KIND, COMPASS_KIND, PROBE_KIND = 2, 3, 4


def run_config_json(sc: Scenario, config: ControllerConfig) -> str:
    """The run's /uuvlab/config text: software version, controller config and scenario."""
    doc = {"software_version": __version__, "controller": config.to_dict(), "scenario": sc.to_dict()}
    return json.dumps(doc, sort_keys=True)


def supports(sc: Scenario) -> bool:
    """Whether ``fastloop`` runs ``sc`` (else ``ClosedLoop`` does): no jitter, no axis-following target.

    With either, when messages arrive depends on draws or on the vehicle's state. A target
    change long after the end (the world would be integrated, and its gusts tabled, up to it)
    is left to the event queue too.
    """
    late = any(t_s > sc.duration_s + 1.0 for t_s, _h in sc.target_changes)
    return sc.recorder_jitter_s == 0.0 and not sc.target_follows_axis and not late


@dataclass(frozen=True)
class Timeline:
    """Every event of a run that the node's decisions do not change, in queue order."""

    t_ns: np.ndarray  # event time
    kind: np.ndarray  # kernel kind: CUT, COMPASS_SAMPLE, PROBE_SAMPLE
    ref: np.ndarray  # compass or probe sample index
    compass_ns: np.ndarray  # sample times
    probe_ns: np.ndarray
    probe_of: np.ndarray  # index into PROBES
    compass_pos: np.ndarray  # event position of each compass sample
    # the messages the node consumes, in order: position, kind (_TARGET/_COMPASS/_PROBE), reference
    consume_pos: np.ndarray
    consume_kind: np.ndarray
    consume_ref: np.ndarray
    targets: tuple[float, ...]  # wrapped heading of each target message
    target_ns: np.ndarray


@dataclass(frozen=True)
class Group:
    """The records of one topic: log times (from the run's start), order keys, and what they hold."""

    topic: str
    table: str | None  # the MissionLog table they fill
    log_ns: np.ndarray
    key: np.ndarray
    rows: np.ndarray  # index into the column arrays behind ``message``
    message: Callable[[int], Any]


@dataclass(frozen=True, eq=False)
class SimColumns:
    """One run's messages as columns (times from the start of the run, ns) and the node's outputs."""

    scenario: Scenario
    config: ControllerConfig
    config_json: str
    line: Timeline
    transport_ns: int
    compute_ns: int
    heading_deg: np.ndarray  # per compass sample
    truth: np.ndarray  # per compass sample: GroundTruth's fields after the stamp
    range_m: np.ndarray  # per probe sample (float32 values)
    range_limits: tuple[float, float]  # float32 min and max range
    plans: list[HeadingPlan]
    plan_at: np.ndarray  # consume index behind each plan
    controls: list[YawControl]
    commands: list[ThrusterCommand]
    control_at: np.ndarray

    @property
    def t0(self) -> int:
        """Absolute time of the run's start (ns)."""
        return self.scenario.start_time_ns

    def _consumed(self, kind: int) -> tuple[np.ndarray, np.ndarray]:
        """(consume index, sample reference) of the messages of one kind the node read."""
        idx = np.nonzero(self.line.consume_kind == kind)[0]
        return idx, self.line.consume_ref[idx]

    @cached_property
    def groups(self) -> tuple[Group, ...]:
        """Every topic's records, the config first."""
        line, t0 = self.line, self.t0
        at = line.t_ns[line.consume_pos]  # arrival of each consumed message
        key = line.consume_pos * 4
        out = [Group(CONFIG_TOPIC, None, np.zeros(1, np.int64), np.full(1, -1), np.zeros(1, np.int64),
                     lambda _k: ConfigText(self.config_json))]  # fmt: skip
        truth, tc = self.truth.tolist(), line.compass_ns.tolist()
        out.append(
            Group(GROUND_TRUTH_TOPIC, "ground_truth", line.compass_ns + self.transport_ns, line.compass_pos * 4,
                  np.arange(len(tc)), lambda k: GroundTruth(t0 + tc[k], *truth[k]))
        )  # fmt: skip
        idx, ref = self._consumed(COMPASS_KIND)
        heading = self.heading_deg.tolist()
        out.append(Group(COMPASS_TOPIC, "heading", at[idx], key[idx], ref,
                         lambda k: HeadingReading(t0 + tc[k], heading[k])))  # fmt: skip
        idx, ref = self._consumed(TARGET_KIND)
        tt, targets = line.target_ns.tolist(), line.targets
        out.append(Group(TARGET_TOPIC, "target", at[idx], key[idx], ref,
                         lambda k: HeadingReading(t0 + tt[k], targets[k])))  # fmt: skip
        idx, ref = self._consumed(PROBE_KIND)
        maker = RangeMaker(self.scenario.sonar.min_range_m, self.scenario.sonar.max_range_m,
                           self.scenario.sonar.field_of_view_rad)  # fmt: skip
        tp, ranges = line.probe_ns.tolist(), self.range_m.tolist()
        for p, probe in enumerate(PROBES):
            mine = line.probe_of[ref] == p

            def reading(k: int, probe: str = probe) -> Any:
                return maker.make(t0 + tp[k], probe, ranges[k])

            out.append(Group(SONAR_TOPICS[probe], "ranges", at[idx[mine]], key[idx[mine]], ref[mine], reading))
        for topic, table, outs, where, sub in (
            (PLAN_TOPIC, "plan", self.plans, self.plan_at, 1),
            (CONTROL_TOPIC, "control", self.controls, self.control_at, 1),
            (THRUSTER_TOPIC, "thrusters", self.commands, self.control_at, 2),
        ):
            out.append(Group(topic, table, at[where] + self.compute_ns, key[where] + sub,
                             np.arange(len(outs)), outs.__getitem__))  # fmt: skip
        return tuple(out)

    @cached_property
    def seq(self) -> tuple[np.ndarray, ...]:
        """Each group's records' places in the recorder's order (log time, then the making order)."""
        log = np.concatenate([g.log_ns for g in self.groups])
        key = np.concatenate([g.key for g in self.groups])
        place = np.empty(len(log), dtype=np.int64)
        place[np.lexsort((key, log))] = np.arange(len(log))
        bounds = np.cumsum([0] + [len(g.log_ns) for g in self.groups])
        return tuple(place[a:b] for a, b in zip(bounds[:-1], bounds[1:]))

    def __len__(self) -> int:
        return sum(len(g.log_ns) for g in self.groups)

    def records(self) -> tuple[Record, ...]:
        """The records ``ClosedLoop.run`` returns for the same scenario and config, in its order."""
        out: list[Any] = [None] * len(self)
        t0 = self.t0
        with no_gc():  # a record and a message per row, none in a cycle
            for g, places in zip(self.groups, self.seq):
                make, topic = g.message, g.topic
                for place, log_ns, row in zip(places.tolist(), g.log_ns.tolist(), g.rows.tolist()):
                    out[place] = Record(topic, t0 + log_ns, make(row))
            return tuple(out)

    def iter_groups(self) -> Iterator[tuple[Group, np.ndarray]]:
        """(group, places) pairs: what a table builder needs."""
        return zip(self.groups, self.seq)
