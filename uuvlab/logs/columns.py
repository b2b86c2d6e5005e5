"""Column names of the MissionLog signal tables: the contract between the
readers (which fill them), and replay, metrics and the dashboard (which read them).

Every table has the common columns first: ``t_s`` (float seconds of the
message's header stamp from the log's start), ``stamp_ns`` (int64 header
stamp), ``log_time_ns`` (int64 time the recorder stored it) and ``seq`` (int64
position of the message in the file's log-time order over all topics, ties in
file order: replay sorts on it).

The tables of uuv_msgs topics (plan, control, thrusters, ground truth) are
derived from the message dataclasses (``uuvlab.onboard.messages``): one
column per payload field, a fixed-size array split into one column per
element (``SPLIT``).

The /uuvlab/config JSON is ``{"software_version": str, "controller":
ControllerConfig.to_dict(), ...}``; further keys (a simulator scenario, say)
may follow.
"""

from __future__ import annotations

import dataclasses
from typing import Any, get_type_hints

from uuvlab.onboard.messages import PROBES, GroundTruth, HeadingPlan, ThrusterCommand, YawControl, payload_fields

COMMON: tuple[str, ...] = ("t_s", "stamp_ns", "log_time_ns", "seq")

#: Table name -> the message dataclass whose payload fields are its columns.
MESSAGE_TABLES: dict[str, type] = {
    "plan": HeadingPlan,
    "control": YawControl,
    "thrusters": ThrusterCommand,
    "ground_truth": GroundTruth,
}

#: Fixed-size array fields -> the columns their elements go to (probe order of PROBES, T1..T4).
SPLIT: dict[str, tuple[str, ...]] = {
    "range_stamps_ns": tuple(f"{p}_stamp_ns" for p in PROBES),
    "ranges_m": tuple(f"{p}_range_m" for p in PROBES),
    "thrust_n": tuple(f"t{k + 1}_n" for k in range(4)),
}


def _added_later(cls: type) -> dict[str, Any]:
    """The payload fields of a message dataclass that have a default, with it: the fields added to
    the uuv_msgs after logs had been recorded without them (DESIGN 4), which such a log is read with."""
    return {
        f.name: f.default
        for f in dataclasses.fields(cls)
        if f.name != "stamp_ns" and f.default is not dataclasses.MISSING
    }


#: Table -> {field: value}: what a log recorded before a field existed reads as (0, "": "not recorded").
ADDED_LATER: dict[str, dict[str, Any]] = {
    table: added for table, cls in MESSAGE_TABLES.items() if (added := _added_later(cls))
}


def message_columns(cls: type) -> tuple[str, ...]:
    """The columns a message dataclass's payload fills, in field order, arrays split."""
    return tuple(col for name in payload_fields(cls) for col in SPLIT.get(name, (name,)))


RANGES = COMMON + ("probe", "range_m", "min_range_m", "max_range_m")
HEADING = COMMON + ("heading_deg",)
TARGET = COMMON + ("heading_deg",)
PLAN = COMMON + message_columns(HeadingPlan)
CONTROL = COMMON + message_columns(YawControl)
THRUSTERS = COMMON + message_columns(ThrusterCommand)
GROUND_TRUTH = COMMON + message_columns(GroundTruth)

#: MissionLog attribute name -> its columns.
TABLES: dict[str, tuple[str, ...]] = {
    "ranges": RANGES,
    "heading": HEADING,
    "target": TARGET,
    "plan": PLAN,
    "control": CONTROL,
    "thrusters": THRUSTERS,
    "ground_truth": GROUND_TRUTH,
}


def _fields_of_type(kind: type) -> frozenset[str]:
    return frozenset(
        f.name
        for cls in MESSAGE_TABLES.values()
        for f in dataclasses.fields(cls)
        if get_type_hints(cls)[f.name] is kind
    )


#: Columns holding labels (the ranges' probe name; str message fields) and flags (bool message fields).
STR_COLUMNS: frozenset[str] = frozenset({"probe"}) | _fields_of_type(str)
BOOL_COLUMNS: frozenset[str] = _fields_of_type(bool)
