"""Drive a fresh onboard HeadingController with a log's recorded inputs.

Nothing of the controller is re-implemented here: the loop hands each event
to the very methods the vehicle's node calls.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from operator import attrgetter
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from uuvlab.gcpause import no_gc
from uuvlab.logs import columns
from uuvlab.onboard import (
    PROBES,
    ControllerConfig,
    HeadingController,
    HeadingPlan,
    ThrusterCommand,
    YawControl,
)
from uuvlab.onboard.messages import STAMP_FIELD, payload_fields

from .errors import ReplayError
from .events import HEADING, RANGE, EventStream, Order, build_events

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog


@dataclass(frozen=True)
class RunOutputs:
    """Raw outputs of one pass, with the source row (``seq``) of the input behind each."""

    plans: list[HeadingPlan]
    plan_inputs: list[int]
    controls: list[YawControl]
    commands: list[ThrusterCommand]
    control_inputs: list[int]


def run_events(config: ControllerConfig, stream: EventStream) -> RunOutputs:
    """The replay loop: every event into a fresh controller, outputs collected."""
    ctl = HeadingController(config)
    on_range, on_heading, on_target = ctl.on_range, ctl.on_heading, ctl.on_target
    plans: list[HeadingPlan] = []
    plan_in: list[int] = []
    controls: list[YawControl] = []
    commands: list[ThrusterCommand] = []
    control_in: list[int] = []
    for kind, stamp, probe, value, lo, hi, src in stream.events:
        if kind == RANGE:
            plan = on_range(stamp, probe, value, lo, hi)
            if plan is not None:
                plans.append(plan)
                plan_in.append(src)
        elif kind == HEADING:
            out = on_heading(stamp, value)
            if out is not None:
                controls.append(out[0])
                commands.append(out[1])
                control_in.append(src)
        else:
            on_target(stamp, value)
    return RunOutputs(plans, plan_in, controls, commands, control_in)


# The output messages' fields, from the one schema source (uuvlab.onboard.messages).
_PLAN_FIELDS = (STAMP_FIELD, *payload_fields(HeadingPlan))
_CONTROL_FIELDS = (STAMP_FIELD, *payload_fields(YawControl))
_COMMAND_FIELDS = (STAMP_FIELD, *payload_fields(ThrusterCommand))


def _columns(objs: list[Any], names: tuple[str, ...]) -> dict[str, Any]:
    """Transpose dataclass objects into columns (attrgetter and zip run in C)."""
    if not objs:
        return {name: [] for name in names}
    return dict(zip(names, zip(*map(attrgetter(*names), objs))))


@dataclass(frozen=True)
class LogTimes:
    """seq -> log_time_ns of the log's input rows, as two sorted arrays."""

    seq: np.ndarray
    log_time_ns: np.ndarray

    @classmethod
    def of(cls, log: MissionLog) -> LogTimes:
        """From the log's sonar and compass tables."""
        seq = np.concatenate([log.ranges["seq"].to_numpy(np.int64), log.heading["seq"].to_numpy(np.int64)])
        t = np.concatenate(
            [log.ranges["log_time_ns"].to_numpy(np.int64), log.heading["log_time_ns"].to_numpy(np.int64)]
        )
        order = np.argsort(seq, kind="stable")
        return cls(seq[order], t[order])

    def lookup(self, seqs: np.ndarray) -> np.ndarray:
        """Log times of the given seqs (0 where unknown)."""
        if len(self.seq) == 0:
            return np.zeros(len(seqs), np.int64)
        k = np.minimum(np.searchsorted(self.seq, seqs), len(self.seq) - 1)
        return np.where(self.seq[k] == seqs, self.log_time_ns[k], 0)


def outputs_to_frames(
    out: RunOutputs, start_ns: int, log_times: LogTimes
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """Re-run outputs as tables with the recorded tables' columns (columns.py).

    ``log_time_ns`` is the log time of the input that produced the output and
    ``seq`` that input's ``seq``: the re-run has no recorder of its own.
    """
    plan = _columns(out.plans, _PLAN_FIELDS)
    stamps = np.array(plan.pop("range_stamps_ns"), np.int64).reshape(-1, 4)
    ranges = np.array(plan.pop("ranges_m"), np.float64).reshape(-1, 4)
    for i, probe in enumerate(PROBES):
        plan[f"{probe}_stamp_ns"] = stamps[:, i]
        plan[f"{probe}_range_m"] = ranges[:, i]
    plan["seq"] = out.plan_inputs
    control = _columns(out.controls, _CONTROL_FIELDS)
    control["seq"] = out.control_inputs
    thrusters = _columns(out.commands, _COMMAND_FIELDS)
    thrust = np.array(thrusters.pop("thrust_n"), np.float64).reshape(-1, 4)
    for i in range(4):
        thrusters[f"t{i + 1}_n"] = thrust[:, i]
    thrusters["seq"] = out.control_inputs
    frames = []
    for data, names in ((plan, columns.PLAN), (control, columns.CONTROL), (thrusters, columns.THRUSTERS)):
        stamp = np.asarray(data["stamp_ns"], np.int64)
        data["stamp_ns"] = stamp
        data["t_s"] = (stamp - start_ns) / 1e9
        data["seq"] = np.asarray(data["seq"], np.int64)
        data["log_time_ns"] = log_times.lookup(data["seq"])
        for key, value in data.items():
            if isinstance(value, tuple):
                data[key] = np.asarray(value, dtype=object if key == "status" else None)
        frames.append(pd.DataFrame({name: data[name] for name in names}))
    return frames[0], frames[1], frames[2]


def log_name(log: MissionLog) -> str:
    """The log's path for messages, or a stand-in."""
    return str(log.meta.path or "<log>")


def resolve_config(
    log: MissionLog, config: ControllerConfig | None, overrides: Mapping[str, Any] | None
) -> tuple[ControllerConfig, ControllerConfig | None, str]:
    """The config to replay with, the recorded one, and where the first came from.

    An unusable recorded config counts as none (the log's issues say why).
    """
    recorded = log.controller_config()
    if config is not None:
        base, source = config, "given"
    elif recorded is not None:
        base, source = recorded, "recorded"
    else:
        base, source = ControllerConfig(), "defaults (the log records no config)"
    if overrides:
        base = base.with_overrides(overrides)
        source += " + overrides " + ", ".join(f"{k}={v!r}" for k, v in overrides.items())
    return base, recorded, source


def check_inputs(log: MissionLog) -> None:
    """Raise ReplayError naming what is missing when the log cannot drive the controller."""
    from uuvlab.logs.explain import NO_MESSAGES, SIGNAL_WORDS, empty_reason, is_empty_log, next_step

    lacking = [s for s in ("ranges", "heading") if len(log.tables[s]) == 0]
    if not lacking:
        return
    missing = [SIGNAL_WORDS[s] for s in lacking]
    if is_empty_log(log):
        raise ReplayError(log_name(log), missing, NO_MESSAGES)
    # each reason names the topic read; the next step is said once for all
    reasons = "; ".join(empty_reason(log, s).split(": ", 1)[1] for s in lacking)
    raise ReplayError(log_name(log), missing, f"{reasons}; {next_step(*lacking)}")


def prepare(log: MissionLog, order: Order) -> EventStream:
    """Check the inputs and build the event stream."""
    check_inputs(log)
    with no_gc():
        return build_events(log, order)
