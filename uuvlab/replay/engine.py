"""Drive a fresh onboard HeadingController with a log's recorded inputs.

Nothing of the controller is re-implemented here: the loop hands each event
to the very methods the vehicle's node calls.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, List, Mapping, Optional, Tuple

import numpy as np
import pandas as pd

from uuvlab.logs import columns
from uuvlab.onboard import PROBES, ConfigError, ControllerConfig, HeadingController, HeadingPlan, ThrusterCommand, YawControl

from .errors import ReplayError
from .events import HEADING, RANGE, EventStream, Order, build_events


@dataclass(frozen=True)
class RunOutputs:
    """Raw outputs of one pass, with the source row (``seq``) of the input behind each."""

    plans: List[HeadingPlan]
    plan_inputs: List[int]
    controls: List[YawControl]
    commands: List[ThrusterCommand]
    control_inputs: List[int]


def run_events(config: ControllerConfig, stream: EventStream) -> RunOutputs:
    """The replay loop: every event into a fresh controller, outputs collected."""
    ctl = HeadingController(config)
    on_range, on_heading, on_target = ctl.on_range, ctl.on_heading, ctl.on_target
    plans: List[HeadingPlan] = []
    plan_in: List[int] = []
    controls: List[YawControl] = []
    commands: List[ThrusterCommand] = []
    control_in: List[int] = []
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


def _frame(data: dict, names: Tuple[str, ...], start_ns: int) -> pd.DataFrame:
    df = pd.DataFrame(data, columns=list(names))
    df["t_s"] = (df["stamp_ns"] - start_ns) / 1e9
    return df


def outputs_to_frames(out: RunOutputs, start_ns: int, seq_to_log_time: Mapping[int, int]) -> Tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """Re-run outputs as tables with the recorded tables' columns (columns.py).

    ``log_time_ns`` is the log time of the input that produced the output and
    ``seq`` that input's ``seq``: the re-run has no recorder of its own.
    """
    p = out.plans
    plan = {
        "stamp_ns": np.fromiter((x.stamp_ns for x in p), np.int64, len(p)),
        "seq": np.asarray(out.plan_inputs, np.int64),
        "heading_stamp_ns": np.fromiter((x.heading_stamp_ns for x in p), np.int64, len(p)),
        "alpha1_deg": [x.alpha1_deg for x in p], "alpha2_deg": [x.alpha2_deg for x in p],
        "alpha3_deg": [x.alpha3_deg for x in p], "desired_heading_deg": [x.desired_heading_deg for x in p],
        "target_heading_deg": [x.target_heading_deg for x in p], "lateral_offset_m": [x.lateral_offset_m for x in p],
        "status": [x.status for x in p],
    }
    for i, probe in enumerate(PROBES):
        plan[f"{probe}_stamp_ns"] = np.fromiter((x.range_stamps_ns[i] for x in p), np.int64, len(p))
        plan[f"{probe}_range_m"] = [x.ranges_m[i] for x in p]
    c = out.controls
    control = {
        "stamp_ns": np.fromiter((x.stamp_ns for x in c), np.int64, len(c)),
        "seq": np.asarray(out.control_inputs, np.int64),
        "plan_stamp_ns": np.fromiter((x.plan_stamp_ns for x in c), np.int64, len(c)),
        "desired_heading_deg": [x.desired_heading_deg for x in c], "error_deg": [x.error_deg for x in c],
        "yaw_moment_nm": [x.yaw_moment_nm for x in c], "surge_force_n": [x.surge_force_n for x in c],
        "sway_force_n": [x.sway_force_n for x in c], "p_term": [x.p_term for x in c],
        "i_term": [x.i_term for x in c], "d_term": [x.d_term for x in c],
    }
    t = out.commands
    thrusters = {
        "stamp_ns": np.fromiter((x.stamp_ns for x in t), np.int64, len(t)),
        "seq": np.asarray(out.control_inputs, np.int64),
        **{f"t{i + 1}_n": [x.thrust_n[i] for x in t] for i in range(4)},
        "scale": [x.scale for x in t], "saturated": [x.saturated for x in t], "yaw_saturated": [x.yaw_saturated for x in t],
    }
    frames = []
    for data, names in ((plan, columns.PLAN), (control, columns.CONTROL), (thrusters, columns.THRUSTERS)):
        seqs = data["seq"]
        data["log_time_ns"] = np.fromiter((seq_to_log_time.get(int(s), 0) for s in seqs), np.int64, len(seqs))
        data["t_s"] = 0.0
        frames.append(_frame(data, names, start_ns))
    return frames[0], frames[1], frames[2]


def log_name(log: Any) -> str:
    """The log's path for messages, or a stand-in."""
    meta = getattr(log, "meta", None)
    return str(getattr(meta, "path", None) or "<log>")


def recorded_config(log: Any) -> Optional[ControllerConfig]:
    """The controller config recorded in the log, if any (a bad one raises ReplayError)."""
    getter = getattr(log, "controller_config", None)
    if callable(getter):
        try:
            return getter()
        except ConfigError as err:
            raise ReplayError(log_name(log), ["usable recorded config"], str(err)) from err
    text = getattr(log, "config_json", None)
    if not text:
        return None
    try:
        return ControllerConfig.from_dict(json.loads(text)["controller"])
    except (ValueError, KeyError, TypeError) as err:
        raise ReplayError(log_name(log), ["usable recorded config"], str(err)) from err


def resolve_config(log: Any, config: Optional[ControllerConfig], overrides: Optional[Mapping[str, Any]]) -> Tuple[ControllerConfig, Optional[ControllerConfig], str]:
    """The config to replay with, the recorded one, and where the first came from."""
    recorded = recorded_config(log)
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


def check_inputs(log: Any) -> None:
    """Raise ReplayError naming what is missing when the log cannot drive the controller."""
    missing = []
    if len(log.ranges) == 0:
        missing.append("sonar ranges")
    if len(log.heading) == 0:
        missing.append("compass heading")
    if missing:
        raise ReplayError(log_name(log), missing, "map them with a topic map if they are under other names")


def prepare(log: Any, order: Order) -> EventStream:
    """Check the inputs and build the event stream."""
    check_inputs(log)
    return build_events(log, order)
