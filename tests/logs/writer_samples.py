"""Sample records for the writer tests, and the way back from decoded ROS messages.

The decoding side is written here independently of uuvlab.logs.writers: it
maps the field names of the .msg files (as any ROS tool decodes them) back to
the contract dataclasses, accepting the time layouts of every decoder used
(rosbags and mcap_ros2: ``sec``/``nanosec``; genpy, i.e. rosbag.Bag and
mcap_ros1: ``secs``/``nsecs``).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Iterator
from dataclasses import fields, is_dataclass, replace
from typing import Any

from uuvlab.logs.contract import (
    COMPASS_TOPIC,
    CONFIG_TOPIC,
    CONTROL_TOPIC,
    GROUND_TRUTH_TOPIC,
    PLAN_TOPIC,
    SONAR_TOPICS,
    TARGET_TOPIC,
    THRUSTER_TOPIC,
    ConfigText,
    GroundTruth,
    HeadingReading,
    RangeReading,
    Record,
)
from uuvlab.onboard import HeadingPlan, ThrusterCommand, YawControl

S = 1_000_000_000
T0 = 1_700_000_000 * S  # a 2023 wall-clock epoch: real recorders stamp in Unix time


def f32(value: float) -> float:
    """What a float32 field gives back: the value rounded to float32 and widened again."""
    return struct.unpack("<f", struct.pack("<f", value))[0]


def sample_records() -> list[Record]:
    """Every contract topic and message type, with values that catch lossy writers.

    Float64 values use all 53 bits (0.1 + 0.2, pi/3, a subnormal, -0.0), ranges
    include NaN (a dropout) and inf, stamps have odd nanoseconds and differ from
    the log times; two records share a log time (order must survive a tie).
    """
    nan = math.nan
    recs: list[Record] = [
        Record(
            CONFIG_TOPIC,
            T0 + 1,
            ConfigText('{"software_version": "0.1.0", "controller": {"pid": {"kp": 0.53}}, "note": "Ω µ"}'),
        ),
        Record(TARGET_TOPIC, T0 + 2, HeadingReading(T0 + 2, 325.0)),
    ]
    for k in range(3):
        base = T0 + S + k * 100_000_000
        for j, probe in enumerate(SONAR_TOPICS):
            rng = [3.1 + 0.1 * j + 1e-9 * k, nan, 0.1 + 0.2, math.inf][j] if k == 1 else 3.25 + j / 3 + k / 7
            recs.append(
                Record(
                    SONAR_TOPICS[probe],
                    base + 25_000_000 * j + 1_234_567,  # received a little after the ping
                    RangeReading(base + 25_000_000 * j + 7, probe, rng, 0.2, 10.0 + k, 0.1 + 0.01 * j),
                )
            )
        recs.append(Record(COMPASS_TOPIC, base + 90_000_000, HeadingReading(base + 89_999_999, 359.99999999999994 - k)))
        recs.append(
            Record(
                PLAN_TOPIC,
                base + 95_000_001,
                HeadingPlan(
                    stamp_ns=base + 75_000_007,
                    heading_stamp_ns=base + 89_999_999 if k else 0,
                    range_stamps_ns=(base + 7, base + 25_000_007, base + 50_000_007, base + 75_000_007),
                    ranges_m=(3.1 + 1e-12 * k, nan, 0.1 + 0.2, -0.0),
                    alpha1_deg=math.pi / 3 * (k + 1),
                    alpha2_deg=5e-324,  # the smallest subnormal
                    alpha3_deg=-1.0 / 3.0,
                    desired_heading_deg=325.00000000000006,
                    target_heading_deg=325.0,
                    lateral_offset_m=-0.9999999999999999,
                    status=("OK", "ONE_SIDE", "NO_WALLS")[k],
                ),
            )
        )
        recs.append(
            Record(
                CONTROL_TOPIC,
                base + 95_000_001,  # same log time as the plan: a tie
                YawControl(
                    base + 89_999_999,
                    base + 75_000_007,
                    325.00000000000006,
                    -34.99999999999999,
                    1.7976931348623157e308,
                    20.0,
                    0.0,
                    1e-310,
                    -2.5,
                    math.e,
                ),
            )
        )
        recs.append(
            Record(
                THRUSTER_TOPIC,
                base + 95_500_000,
                ThrusterCommand(
                    (10.123456789012345, -45.0, 44.99999999999999, 0.1 + 0.7),
                    0.5 ** (k + 1),
                    k > 0,
                    k == 2,
                    base + 89_999_999,
                ),
            )
        )
        recs.append(
            Record(
                GROUND_TRUTH_TOPIC,
                base + 96_000_000,
                GroundTruth(
                    base + 90_000_000,
                    1.0 / 7.0,
                    160.0 - 1e-13,
                    359.99999999999994,
                    -1.0 + 1e-15,
                    2.0**-30,
                    1.0000000000000002,
                    -0.0,
                    nan,
                ),
            )
        )
    return recs


def expected(record: Record) -> Record:
    """The record as a reader must see it: Range's float32 fields rounded, everything else exact."""
    m = record.message
    if isinstance(m, RangeReading):
        m = replace(
            m,
            range_m=f32(m.range_m),
            min_range_m=f32(m.min_range_m),
            max_range_m=f32(m.max_range_m),
            field_of_view_rad=f32(m.field_of_view_rad),
        )
    return Record(record.topic, record.log_time_ns, m)


def bits(value: Any) -> Any:
    """A comparable form where floats compare by their 64 bits (NaN == NaN, -0.0 != 0.0)."""
    if isinstance(value, bool):
        return value
    if isinstance(value, float):
        return ("f64", struct.pack("<d", value).hex())
    if isinstance(value, int):
        return int(value)
    if isinstance(value, (tuple, list)):
        return tuple(bits(v) for v in value)
    if is_dataclass(value):
        return (type(value).__name__, tuple((f.name, bits(getattr(value, f.name))) for f in fields(value)))
    return value


def stamp_ns(stamp: Any) -> int:
    """ns of a decoded ROS time (rosbags/mcap_ros2 ``sec``/``nanosec``, genpy ``secs``/``nsecs``)."""
    if hasattr(stamp, "nanosec"):
        return int(stamp.sec) * S + int(stamp.nanosec)
    return int(stamp.secs) * S + int(stamp.nsecs)


def _floats(seq: Any) -> tuple[float, ...]:
    return tuple(float(x) for x in seq)


def to_message(topic: str, msg: Any) -> Any:
    """The contract dataclass a decoded ROS message on ``topic`` stands for."""
    if topic == CONFIG_TOPIC:
        return ConfigText(msg.data)
    st = stamp_ns(msg.header.stamp)
    if topic in SONAR_TOPICS.values():
        return RangeReading(
            st,
            msg.header.frame_id,
            float(msg.range),
            float(msg.min_range),
            float(msg.max_range),
            float(msg.field_of_view),
        )
    if topic in (COMPASS_TOPIC, TARGET_TOPIC):
        return HeadingReading(st, float(msg.heading_deg))
    if topic == PLAN_TOPIC:
        return HeadingPlan(
            st,
            int(msg.heading_stamp_ns),
            tuple(int(x) for x in msg.range_stamps_ns),
            _floats(msg.ranges_m),
            float(msg.alpha1_deg),
            float(msg.alpha2_deg),
            float(msg.alpha3_deg),
            float(msg.desired_heading_deg),
            float(msg.target_heading_deg),
            float(msg.lateral_offset_m),
            str(msg.status),
        )
    if topic == CONTROL_TOPIC:
        return YawControl(
            st,
            int(msg.plan_stamp_ns),
            float(msg.desired_heading_deg),
            float(msg.error_deg),
            float(msg.yaw_moment_nm),
            float(msg.surge_force_n),
            float(msg.sway_force_n),
            float(msg.p_term),
            float(msg.i_term),
            float(msg.d_term),
        )
    if topic == THRUSTER_TOPIC:
        return ThrusterCommand(
            _floats(msg.thrust_n), float(msg.scale), bool(msg.saturated), bool(msg.yaw_saturated), st
        )
    if topic == GROUND_TRUTH_TOPIC:
        return GroundTruth(
            st,
            float(msg.x_m),
            float(msg.y_m),
            float(msg.heading_deg),
            float(msg.lateral_offset_m),
            float(msg.station_m),
            float(msg.surge_mps),
            float(msg.sway_mps),
            float(msg.yaw_rate_dps),
        )
    raise AssertionError(f"unexpected topic {topic}")


def assert_same(decoded: list[Record], written: list[Record]) -> None:
    """Decoded records equal the written ones (after float32 rounding of ranges), bit for bit, in order."""
    want = [bits(expected(r)) for r in written]
    got = [bits(r) for r in decoded]
    assert len(got) == len(want)
    for i, (g, w) in enumerate(zip(got, want)):
        assert g == w, f"record {i}: {decoded[i]} != {expected(written[i])}"


def many_records(n_frames: int) -> Iterator[Record]:
    """A long, plain stream (4 probes + compass per 0.1 s frame) to cross chunk boundaries."""
    for k in range(n_frames):
        base = T0 + k * 100_000_000
        for j, probe in enumerate(SONAR_TOPICS):
            yield Record(
                SONAR_TOPICS[probe],
                base + j * 1000 + 500,
                RangeReading(base + j * 1000, probe, 3.0 + (k % 50) / 64, 0.2, 10.0),
            )
        yield Record(COMPASS_TOPIC, base + 90_000, HeadingReading(base + 80_000, (k * 0.37) % 360.0))


def ros1_file_order(path: Any) -> list[tuple[str, int]]:
    """(topic, log time) of every message in the physical order of an uncompressed ROS 1 bag.

    A minimal scan of the bag 2.0 record layout (header length, ``name=value``
    fields, data length, data), independent of any bag library: index-based
    readers (rosbags, rosbag.Bag) merge per-connection indexes and so return
    equal log times in connection order, not in the order they were written.
    """
    raw = open(path, "rb").read()
    assert raw.startswith(b"#ROSBAG V2.0\n")

    def records(buf: bytes, pos: int) -> Iterator[tuple[dict, bytes]]:
        while pos < len(buf):
            (hlen,) = struct.unpack_from("<I", buf, pos)
            header, end = {}, pos + 4 + hlen
            p = pos + 4
            while p < end:
                (flen,) = struct.unpack_from("<I", buf, p)
                name, _, value = buf[p + 4 : p + 4 + flen].partition(b"=")
                header[name.decode()] = value
                p += 4 + flen
            (dlen,) = struct.unpack_from("<I", buf, end)
            yield header, buf[end + 4 : end + 4 + dlen]
            pos = end + 4 + dlen

    topics: dict = {}
    out: list[tuple[str, int]] = []
    for header, data in records(raw, 13):
        if header["op"] != b"\x05":  # only chunks hold messages
            continue
        assert header["compression"] == b"none", "scan uncompressed bags only"
        for h, _ in records(data, 0):
            if h["op"] == b"\x07":  # connection
                topics[struct.unpack("<I", h["conn"])[0]] = h["topic"].decode()
            elif h["op"] == b"\x02":  # message data
                secs, nsecs = struct.unpack("<II", h["time"])
                out.append((topics[struct.unpack("<I", h["conn"])[0]], secs * S + nsecs))
    return out
