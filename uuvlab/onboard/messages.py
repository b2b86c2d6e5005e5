"""Messages in and out of the onboard package, as frozen dataclasses.

Times are integer nanoseconds (``*_ns``), angles degrees, lengths metres,
forces newtons, moments newton-metres. Stamps of 0 mean "none".

These dataclasses are the one source of the uuv_msgs schema: ``UUV_MSGS``
names the dataclass behind each ``msg/*.msg`` file, ``msg_fields`` gives its
fields as the .msg declares them (a test holds the files to it), and
``payload_fields`` is what the node, the writers and the log tables copy.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple, get_args, get_origin, get_type_hints

#: Probe names in the order used by every 4-tuple (l1, l2, l3, l4 of the paper).
PROBES: Tuple[str, str, str, str] = ("bow_right", "stern_right", "bow_left", "stern_left")


class PlanStatus:
    """Values of ``HeadingPlan.status`` (plain strings, so they serialize as is)."""

    OK = "OK"
    ONE_SIDE = "ONE_SIDE"
    NO_WALLS = "NO_WALLS"
    NO_HEADING = "NO_HEADING"
    ALL = (OK, ONE_SIDE, NO_WALLS, NO_HEADING)


@dataclass(frozen=True)
class SonarFrame:
    """One reading of each probe, stamped with the newest of them.

    A range of ``None`` or NaN means the probe gave no usable reading.
    ``range_stamps_ns`` holds each reading's own stamp (probe order of
    ``PROBES``); ``None`` means all four were taken at ``stamp_ns``.
    """

    bow_right: Optional[float]
    stern_right: Optional[float]
    bow_left: Optional[float]
    stern_left: Optional[float]
    stamp_ns: int
    range_stamps_ns: Optional[Tuple[int, int, int, int]] = None

    def ranges_m(self) -> Tuple[float, float, float, float]:
        """The four ranges in probe order, ``None`` turned into NaN."""
        nan = math.nan
        return (
            nan if self.bow_right is None else float(self.bow_right),
            nan if self.stern_right is None else float(self.stern_right),
            nan if self.bow_left is None else float(self.bow_left),
            nan if self.stern_left is None else float(self.stern_left),
        )

    def stamps_ns(self) -> Tuple[int, int, int, int]:
        """The four readings' stamps in probe order."""
        if self.range_stamps_ns is None:
            s = self.stamp_ns
            return (s, s, s, s)
        return self.range_stamps_ns


@dataclass(frozen=True)
class HeadingPlan:
    """The planner's output for one sonar frame (DESIGN 3.1, topic /heading/plan)."""

    stamp_ns: int
    heading_stamp_ns: int
    range_stamps_ns: Tuple[int, int, int, int]
    ranges_m: Tuple[float, float, float, float]
    alpha1_deg: float
    alpha2_deg: float
    alpha3_deg: float
    desired_heading_deg: float
    target_heading_deg: float
    lateral_offset_m: float
    status: str
    #: Stamp of the target heading the plan used (0 = none received: the configured one or the held heading).
    target_stamp_ns: int = 0
    #: The probes (digits, index in PROBES) of the range readings consumed since the previous plan, in the
    #: order they were consumed; the last one completed this frame. Which readings a frame holds, and when
    #: it completes, depends on that order (the node's callbacks run in one thread per topic): replay
    #: follows it. Empty in logs recorded before it was (DESIGN 6).
    range_order: str = ""


@dataclass(frozen=True)
class PidTerms:
    """One PID step: the three terms and the limited output, all in N·m."""

    p: float
    i: float
    d: float
    output: float


@dataclass(frozen=True)
class YawControl:
    """The heading controller's output for one compass reading (/heading/control)."""

    stamp_ns: int
    plan_stamp_ns: int
    desired_heading_deg: float
    error_deg: float
    yaw_moment_nm: float
    surge_force_n: float
    sway_force_n: float
    p_term: float
    i_term: float
    d_term: float
    #: Stamp of the target heading consumed before this compass reading (0 = none received).
    target_stamp_ns: int = 0


@dataclass(frozen=True)
class ThrusterCommand:
    """Thrusts T1..T4 after heading-priority allocation (/thrusters/command).

    ``scale`` is the factor applied to the surge and sway forces; ``saturated``
    is set whenever anything was scaled, ``yaw_saturated`` when the yaw moment
    alone did not fit and was scaled down too.
    """

    thrust_n: Tuple[float, float, float, float]
    scale: float
    saturated: bool
    yaw_saturated: bool
    stamp_ns: int = 0


@dataclass(frozen=True)
class HeadingReading:
    """A compass heading (uuv_msgs/Heading), or a target heading on /heading/target."""

    stamp_ns: int
    heading_deg: float


@dataclass(frozen=True)
class GroundTruth:
    """The simulated vehicle's true state (uuv_msgs/GroundTruth on /sim/ground_truth)."""

    stamp_ns: int
    x_m: float
    y_m: float
    heading_deg: float
    lateral_offset_m: float
    station_m: float
    surge_mps: float
    sway_mps: float
    yaw_rate_dps: float


#: The dataclass behind each uuv_msgs type (``msg/<name>.msg``).
UUV_MSGS: Dict[str, type] = {
    "Heading": HeadingReading,
    "HeadingPlan": HeadingPlan,
    "YawControl": YawControl,
    "ThrusterCommand": ThrusterCommand,
    "GroundTruth": GroundTruth,
}

#: The dataclass field a message's ``std_msgs/Header header`` stamp comes from.
STAMP_FIELD = "stamp_ns"
HEADER_TYPE = "std_msgs/Header"

_ROS_SCALARS: Dict[object, str] = {int: "int64", float: "float64", bool: "bool", str: "string"}


def _ros_type(owner: str, name: str, hint: object) -> str:
    """The .msg type of one dataclass field: a scalar, or a fixed-size array for a homogeneous tuple."""
    if hint in _ROS_SCALARS:
        return _ROS_SCALARS[hint]
    args = get_args(hint)
    if get_origin(hint) is tuple and args and all(a is args[0] for a in args) and args[0] in _ROS_SCALARS:
        return f"{_ROS_SCALARS[args[0]]}[{len(args)}]"
    raise TypeError(f"{owner}.{name}: {hint!r} has no uuv_msgs field type")


_PAYLOAD: Dict[type, Tuple[str, ...]] = {}


def payload_fields(cls: type) -> Tuple[str, ...]:
    """The field names of a message dataclass after its header stamp, in .msg order."""
    names = _PAYLOAD.get(cls)
    if names is None:  # the node asks for every message it publishes: look the fields up once
        names = _PAYLOAD[cls] = tuple(f.name for f in dataclasses.fields(cls) if f.name != STAMP_FIELD)
    return names


def msg_fields(cls: type) -> List[Tuple[str, str]]:
    """(type, name) of each field as the message's .msg file declares them: the header, then the payload."""
    hints = get_type_hints(cls)
    if STAMP_FIELD not in hints:
        raise TypeError(f"{cls.__name__} has no {STAMP_FIELD} field for its header")
    fields = [(HEADER_TYPE, "header")]
    fields += [(_ros_type(cls.__name__, name, hints[name]), name) for name in payload_fields(cls)]
    return fields
