"""The vehicle's topic contract (DESIGN 4) and the records a recorder stores.

A ``Record`` is one message as a recorder sees it: the topic, the log time
(when it would have been received) and the message, whose own ``stamp_ns`` is
the sensor's time. The uuv_msgs dataclasses are ``uuvlab.onboard.messages``'
(the one source of that schema), re-exported here beside ``RangeReading`` and
``ConfigText``, which carry the two stock ROS types. The simulator produces records, the writers serialize
them, the readers turn files back into signals.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uuvlab.onboard.messages import GroundTruth, HeadingPlan, HeadingReading, ThrusterCommand, YawControl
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

__all__ = [
    "COMPASS_TOPIC",
    "CONFIG_TOPIC",
    "CONTROL_TOPIC",
    "GROUND_TRUTH_TOPIC",
    "LATCHED_TOPICS",
    "PLAN_TOPIC",
    "SONAR_TOPICS",
    "TARGET_TOPIC",
    "THRUSTER_TOPIC",
    "TOPIC_TYPES",
    "ConfigText",
    "GroundTruth",
    "HeadingPlan",
    "HeadingReading",
    "Message",
    "RangeReading",
    "Record",
    "ThrusterCommand",
    "YawControl",
    "float32",
]

#: ROS 2 style type names of each contract topic (ROS 1: drop the "/msg").
TOPIC_TYPES: dict[str, str] = {
    **dict.fromkeys(SONAR_TOPICS.values(), "sensor_msgs/msg/Range"),
    COMPASS_TOPIC: "uuv_msgs/msg/Heading",
    TARGET_TOPIC: "uuv_msgs/msg/Heading",
    PLAN_TOPIC: "uuv_msgs/msg/HeadingPlan",
    CONTROL_TOPIC: "uuv_msgs/msg/YawControl",
    THRUSTER_TOPIC: "uuv_msgs/msg/ThrusterCommand",
    GROUND_TRUTH_TOPIC: "uuv_msgs/msg/GroundTruth",
    CONFIG_TOPIC: "std_msgs/msg/String",
}

#: Topics published latched (transient local): late subscribers still get them.
LATCHED_TOPICS: tuple[str, ...] = (TARGET_TOPIC, CONFIG_TOPIC)


def float32(value: float) -> float:
    """The value a float32 message field holds (out of range -> inf, NaN stays NaN)."""
    with np.errstate(over="ignore"):
        return float(np.float32(value))


@dataclass(frozen=True)
class RangeReading:
    """One probe reading, as a sensor_msgs/Range carries it.

    sensor_msgs/Range's fields are float32: the values are rounded to float32
    on construction, so the node (live or simulated) consumes exactly what the
    log will hold, and replay sees the same bits.
    """

    stamp_ns: int
    probe: str
    range_m: float
    min_range_m: float
    max_range_m: float
    field_of_view_rad: float = 0.1

    def __post_init__(self) -> None:
        for name in ("range_m", "min_range_m", "max_range_m", "field_of_view_rad"):
            object.__setattr__(self, name, float32(getattr(self, name)))


@dataclass(frozen=True)
class ConfigText:
    """The JSON on /uuvlab/config: controller config and software version."""

    json: str


Message = RangeReading | HeadingReading | HeadingPlan | YawControl | ThrusterCommand | GroundTruth | ConfigText


@dataclass(frozen=True)
class Record:
    """One stored message: topic, log time (receive time, ns) and the message."""

    topic: str
    log_time_ns: int
    message: Message
