"""Records -> rosbags message objects, ready for the typestores' serializers.

One mapping for every format: the ROS 1 and ROS 2 typestores share field
names (only ``std_msgs/Header`` differs: ROS 1 has ``seq``), so a single
function builds both flavours. The uuv_msgs messages are built from their
dataclasses' fields (``uuvlab.onboard.messages.msg_fields``), field by field
in the type the .msg declares.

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
from typing import Any

import numpy as np
from rosbags.typesys.store import Typestore

from uuvlab.logs.contract import (
    CONFIG_TOPIC,
    GROUND_TRUTH_TOPIC,
    SONAR_TOPICS,
    TARGET_TOPIC,
    TOPIC_TYPES,
    ConfigText,
    RangeReading,
    Record,
)
from uuvlab.logs.errors import LogWriteError
from uuvlab.logs.types import Flavour
from uuvlab.onboard.messages import STAMP_FIELD, UUV_MSGS, msg_fields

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
    **{f"uuv_msgs/msg/{name}": cls for name, cls in UUV_MSGS.items()},
    "std_msgs/msg/String": ConfigText,
}

_MSG_NAME: dict[type, str] = {cls: name for name, cls in UUV_MSGS.items()}

#: .msg scalar type -> what rosbags' message classes hold for it.
_SCALARS: dict[str, Callable[[Any], object]] = {"int64": int, "float64": float, "bool": bool, "string": str}
_ARRAYS: dict[str, type[np.generic]] = {"int64": np.int64, "float64": np.float64}


#: field, fixed array size (0: a scalar), converter
_Converter = tuple[str, int, Callable[[Any], object]]
_CONVERTERS: dict[type, tuple[_Converter, ...]] = {}


def _array_of(dtype: type[np.generic]) -> Callable[[Any], object]:
    return lambda v: np.array(v, dtype=dtype)


def _payload_converters(cls: type) -> tuple[_Converter, ...]:
    """(field, fixed array size or 0, converter) for each payload field of a uuv_msgs dataclass."""
    known = _CONVERTERS.get(cls)
    if known is not None:
        return known
    out: list[_Converter] = []
    for ros_type, name in msg_fields(cls)[1:]:
        base, _, size = ros_type.partition("[")
        if size:
            out.append((name, int(size.rstrip("]")), _array_of(_ARRAYS[base])))
        else:
            out.append((name, 0, _SCALARS[base]))
    found = _CONVERTERS[cls] = tuple(out)
    return found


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
            ConfigText: self._config,
            **dict.fromkeys(UUV_MSGS.values(), self._uuv),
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

    def _msg(self, name: str, **fields: Any) -> object:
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

    def _uuv(self, index: int, topic: str, m: object) -> object:
        """A uuv_msgs message: the header, then every payload field in its .msg type."""
        cls = type(m)
        fields: dict[str, Any] = {"header": self.header(index, topic, getattr(m, STAMP_FIELD))}
        for name, size, conv in _payload_converters(cls):
            value = getattr(m, name)
            if size and len(value) != size:
                raise LogWriteError(
                    self.path, f"record {index}: a {cls.__name__} needs {size} values in {name}, got {len(value)}"
                )
            fields[name] = conv(value)
        return self._msg(f"uuv_msgs/msg/{_MSG_NAME[cls]}", **fields)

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
