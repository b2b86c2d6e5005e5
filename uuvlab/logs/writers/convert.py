"""Records -> rosbags message objects, ready for the typestores' serializers.

One mapping for every format: the ROS 1 and ROS 2 typestores share field
names (only ``std_msgs/Header`` differs: ROS 1 has ``seq``), so a single
function builds both flavours.

Precision: uuv_msgs fields are float64 and round-trip bit for bit (NaN
included). ``sensor_msgs/Range`` stores ``field_of_view``, ``min_range``,
``max_range`` and ``range`` as float32, as ROS defines it: a range of 3.1 m
is read back as ``float32(3.1)`` = 3.0999999046325684 m (about 7 significant
digits, a relative error below 6e-8, 0.2 um at 3 m). ``RangeReading`` rounds
to float32 on construction (``contract.float32``: NaN stays NaN, a value
beyond float32's range becomes +-inf), so what a reader sees is exactly the
record's value widened to float64.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rosbags.typesys.store import Typestore

from uuvlab.logs.contract import (
    CONFIG_TOPIC,
    GROUND_TRUTH_TOPIC,
    SONAR_TOPICS,
    TARGET_TOPIC,
    TOPIC_TYPES,
    ConfigText,
    GroundTruth,
    HeadingReading,
    RangeReading,
    Record,
)
from uuvlab.logs.errors import LogWriteError
from uuvlab.logs.types import Flavour
from uuvlab.onboard import HeadingPlan, ThrusterCommand, YawControl

NS_PER_S = 1_000_000_000

#: Largest stamp each flavour's ``time`` can hold. ROS 2's builtin_interfaces/Time
#: has int32 seconds; ROS 1's time has uint32 seconds, but rosbags serializes
#: it through the same int32 field, so both end in January 2038.
MAX_STAMP_NS: dict[str, int] = {"ros1": (2**31) * NS_PER_S - 1, "ros2": (2**31) * NS_PER_S - 1}

#: Frame of the messages measured on or commanded to the vehicle body.
BODY_FRAME = "base_link"

#: The dataclass each message type carries.
MESSAGE_CLASSES: dict[str, type[object]] = {
    "sensor_msgs/msg/Range": RangeReading,
    "uuv_msgs/msg/Heading": HeadingReading,
    "uuv_msgs/msg/HeadingPlan": HeadingPlan,
    "uuv_msgs/msg/YawControl": YawControl,
    "uuv_msgs/msg/ThrusterCommand": ThrusterCommand,
    "uuv_msgs/msg/GroundTruth": GroundTruth,
    "std_msgs/msg/String": ConfigText,
}

_PROBE_OF_TOPIC = {topic: probe for probe, topic in SONAR_TOPICS.items()}


@dataclass(frozen=True)
class Encoded:
    """One record serialized: its topic, type name, log time and bytes."""

    topic: str
    msgtype: str
    log_time_ns: int
    data: bytes


def frame_id(topic: str) -> str:
    """The header frame_id a topic's messages carry.

    Ranges are in their probe's frame (the probe name); the target heading is
    an operator's command and the ground truth a world-frame state, so they
    carry no body frame (""); everything else is measured on the body.
    """
    if topic in _PROBE_OF_TOPIC:
        return _PROBE_OF_TOPIC[topic]
    if topic in (TARGET_TOPIC, GROUND_TRUTH_TOPIC, CONFIG_TOPIC):
        return ""
    return BODY_FRAME


def check_time(path: Path, index: int, what: str, value_ns: object, flavour: Flavour) -> int:
    """``value_ns`` as an int within what the flavour's time type holds, or LogWriteError."""
    if isinstance(value_ns, bool) or not isinstance(value_ns, (int, np.integer)):
        raise LogWriteError(path, f"record {index}: {what} must be integer nanoseconds, got {value_ns!r}")
    value = int(value_ns)
    if not 0 <= value <= MAX_STAMP_NS[flavour]:
        raise LogWriteError(
            path, f"record {index}: {what} {value} ns is outside the {flavour} time range [0, {MAX_STAMP_NS[flavour]}]"
        )
    return value


class _Builder:
    """Builds rosbags message objects of one typestore."""

    def __init__(self, store: Typestore, flavour: Flavour, path: Path) -> None:
        self.store = store
        self.flavour = flavour
        self.path = path
        self._seq: dict[str, int] = {}
        self._time = store.types["builtin_interfaces/msg/Time"]
        self._header = store.types["std_msgs/msg/Header"]
        self._by_class: dict[type[object], Callable[[int, str, object], object]] = {
            RangeReading: self._range,
            HeadingReading: self._heading,
            HeadingPlan: self._plan,
            YawControl: self._control,
            ThrusterCommand: self._thrusters,
            GroundTruth: self._ground_truth,
            ConfigText: self._config,
        }

    def header(self, index: int, topic: str, stamp_ns: int) -> object:
        """A std_msgs/Header; ROS 1's ``seq`` counts per topic, as a publisher's does."""
        stamp = check_time(self.path, index, "header stamp", stamp_ns, self.flavour)
        sec, nanosec = divmod(stamp, NS_PER_S)
        time = self._time(sec=sec, nanosec=nanosec)
        if self.flavour == "ros1":
            seq = self._seq.get(topic, 0)
            self._seq[topic] = seq + 1
            return self._header(seq=seq, stamp=time, frame_id=frame_id(topic))
        return self._header(stamp=time, frame_id=frame_id(topic))

    def build(self, index: int, topic: str, message: object) -> object:
        """The rosbags message object for ``message`` on ``topic``."""
        return self._by_class[type(message)](index, topic, message)

    def _msg(self, name: str, **fields: object) -> object:
        return self.store.types[name](**fields)

    def _range(self, index: int, topic: str, m: object) -> object:
        assert isinstance(m, RangeReading)
        if m.probe != _PROBE_OF_TOPIC[topic]:
            raise LogWriteError(self.path, f"record {index}: a reading of probe {m.probe!r} on {topic}")
        return self._msg(
            "sensor_msgs/msg/Range",
            header=self.header(index, topic, m.stamp_ns),
            radiation_type=0,  # ULTRASOUND: the four probes are ultrasonic
            field_of_view=float(m.field_of_view_rad),
            min_range=float(m.min_range_m),
            max_range=float(m.max_range_m),
            range=float(m.range_m),
        )

    def _heading(self, index: int, topic: str, m: object) -> object:
        assert isinstance(m, HeadingReading)
        return self._msg(
            "uuv_msgs/msg/Heading", header=self.header(index, topic, m.stamp_ns), heading_deg=float(m.heading_deg)
        )

    def _plan(self, index: int, topic: str, m: object) -> object:
        assert isinstance(m, HeadingPlan)
        if len(m.range_stamps_ns) != 4 or len(m.ranges_m) != 4:
            raise LogWriteError(self.path, f"record {index}: a HeadingPlan needs 4 range stamps and 4 ranges")
        return self._msg(
            "uuv_msgs/msg/HeadingPlan",
            header=self.header(index, topic, m.stamp_ns),
            heading_stamp_ns=int(m.heading_stamp_ns),
            range_stamps_ns=np.array(m.range_stamps_ns, dtype=np.int64),
            ranges_m=np.array(m.ranges_m, dtype=np.float64),
            alpha1_deg=float(m.alpha1_deg),
            alpha2_deg=float(m.alpha2_deg),
            alpha3_deg=float(m.alpha3_deg),
            desired_heading_deg=float(m.desired_heading_deg),
            target_heading_deg=float(m.target_heading_deg),
            lateral_offset_m=float(m.lateral_offset_m),
            status=str(m.status),
        )

    def _control(self, index: int, topic: str, m: object) -> object:
        assert isinstance(m, YawControl)
        return self._msg(
            "uuv_msgs/msg/YawControl",
            header=self.header(index, topic, m.stamp_ns),
            plan_stamp_ns=int(m.plan_stamp_ns),
            desired_heading_deg=float(m.desired_heading_deg),
            error_deg=float(m.error_deg),
            yaw_moment_nm=float(m.yaw_moment_nm),
            surge_force_n=float(m.surge_force_n),
            sway_force_n=float(m.sway_force_n),
            p_term=float(m.p_term),
            i_term=float(m.i_term),
            d_term=float(m.d_term),
        )

    def _thrusters(self, index: int, topic: str, m: object) -> object:
        assert isinstance(m, ThrusterCommand)
        if len(m.thrust_n) != 4:
            raise LogWriteError(self.path, f"record {index}: a ThrusterCommand needs 4 thrusts, got {len(m.thrust_n)}")
        return self._msg(
            "uuv_msgs/msg/ThrusterCommand",
            header=self.header(index, topic, m.stamp_ns),
            thrust_n=np.array(m.thrust_n, dtype=np.float64),
            scale=float(m.scale),
            saturated=bool(m.saturated),
            yaw_saturated=bool(m.yaw_saturated),
        )

    def _ground_truth(self, index: int, topic: str, m: object) -> object:
        assert isinstance(m, GroundTruth)
        return self._msg(
            "uuv_msgs/msg/GroundTruth",
            header=self.header(index, topic, m.stamp_ns),
            x_m=float(m.x_m),
            y_m=float(m.y_m),
            heading_deg=float(m.heading_deg),
            lateral_offset_m=float(m.lateral_offset_m),
            station_m=float(m.station_m),
            surge_mps=float(m.surge_mps),
            sway_mps=float(m.sway_mps),
            yaw_rate_dps=float(m.yaw_rate_dps),
        )

    def _config(self, index: int, topic: str, m: object) -> object:
        assert isinstance(m, ConfigText)
        return self._msg("std_msgs/msg/String", data=str(m.json))


class Encoder:
    """Validates records and serializes them for one flavour (ROS 1 or CDR).

    ``encode(index, record)`` checks the topic is in the contract, that the
    message is the topic's dataclass and that times fit the format, and
    raises ``LogWriteError`` naming the output path and the record otherwise.
    """

    def __init__(self, store: Typestore, flavour: Flavour, path: Path) -> None:
        self.flavour = flavour
        self.path = path
        self._store = store
        self._builder = _Builder(store, flavour, path)

    def encode(self, index: int, record: object) -> Encoded:
        """The serialized form of the ``index``-th record."""
        if not isinstance(record, Record):
            raise LogWriteError(self.path, f"record {index}: expected a Record, got {type(record).__name__}")
        topic = record.topic
        msgtype = TOPIC_TYPES.get(topic)
        if msgtype is None:
            raise LogWriteError(self.path, f"record {index}: unknown topic {topic!r} (not in the topic contract)")
        expected = MESSAGE_CLASSES[msgtype]
        if type(record.message) is not expected:
            raise LogWriteError(
                self.path,
                f"record {index}: {topic} carries {expected.__name__}, got {type(record.message).__name__}",
            )
        log_time = check_time(self.path, index, "log time", record.log_time_ns, self.flavour)
        msg = self._builder.build(index, topic, record.message)
        try:
            if self.flavour == "ros1":
                data = bytes(self._store.serialize_ros1(msg, msgtype))
            else:
                data = bytes(self._store.serialize_cdr(msg, msgtype))
        except (struct.error, OverflowError, ValueError, TypeError) as err:
            raise LogWriteError(self.path, f"record {index} on {topic}: cannot serialize: {err}") from err
        return Encoded(topic, msgtype, log_time, data)
