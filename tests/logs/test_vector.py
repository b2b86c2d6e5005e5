"""Batch decoding by layout (uuvlab.logs.ingest.vector) against rosbags' own deserializer.

Random messages of every type the platform reads (and a few with strings,
sequences and arrays of structs) are written with rosbags' serializers (ROS 1,
CDR little- and big-endian), decoded as one batch, and every field compared
with what rosbags' deserializer returns for that message, bit for bit (floats
come from random bit patterns, so NaN payloads, +-inf and subnormals occur).
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rosbags.interfaces import Nodetype

from uuvlab.logs.ingest.vector import COUNTERS, MAX_GROUPS, decode_batch
from uuvlab.logs.types import typestore

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog

TYPES = (
    "sensor_msgs/msg/Range",
    "std_msgs/msg/Float64",
    "uuv_msgs/msg/Heading",
    "uuv_msgs/msg/HeadingPlan",
    "uuv_msgs/msg/YawControl",
    "uuv_msgs/msg/ThrusterCommand",
    "uuv_msgs/msg/GroundTruth",
    "nav_msgs/msg/Odometry",
    "sensor_msgs/msg/Imu",
    "sensor_msgs/msg/MagneticField",
    "geometry_msgs/msg/PoseStamped",
    "std_msgs/msg/Float64MultiArray",
    "sensor_msgs/msg/LaserScan",
    "sensor_msgs/msg/JointState",
    "std_msgs/msg/Empty",
)
#: (typestore flavour, serialization, little-endian)
WIRES = (("ros1", "ros1", True), ("ros2", "cdr", True), ("ros2", "cdr", False))

_INTS = {
    "int8": (-(2**7), 2**7 - 1),
    "byte": (-(2**7), 2**7 - 1),
    "uint8": (0, 2**8 - 1),
    "char": (0, 2**8 - 1),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint64": (0, 2**64 - 1),
}
_NP = {"bool": np.bool_, "byte": np.int8, "char": np.uint8, "float32": np.float32, "float64": np.float64}


def _scalar(typ: str) -> st.SearchStrategy[Any]:
    if typ == "bool":
        return st.booleans()
    if typ == "string":
        return st.sampled_from(["", "base_link", "odom", "ok"]) | st.text(max_size=6)
    if typ == "float32":
        return st.integers(0, 2**32 - 1).map(lambda b: struct.unpack("<f", struct.pack("<I", b))[0])
    if typ == "float64":
        return st.integers(0, 2**64 - 1).map(lambda b: struct.unpack("<d", struct.pack("<Q", b))[0])
    lo, hi = _INTS[typ]
    return st.integers(lo, hi)


def _values(store: Any, desc: Any, n: int | None) -> st.SearchStrategy[Any]:
    """n values of ``desc`` (a fixed count, or None: 0..3 of them) as rosbags' classes want them."""
    count = st.just(n) if n is not None else st.integers(0, 3)
    if desc[0] == Nodetype.BASE:
        typ = desc[1][0]
        items = count.flatmap(lambda k: st.lists(_scalar(typ), min_size=k, max_size=k))
        if typ == "string":
            return items
        return items.map(lambda v: np.array(v, dtype=_NP.get(typ, typ)))
    return count.flatmap(lambda k: st.lists(message(store, desc[1]), min_size=k, max_size=k))


def message(store: Any, msgtype: str) -> st.SearchStrategy[Any]:
    """A random message of ``msgtype`` (rosbags' generated class)."""
    fields = {}
    for name, (kind, sub) in store.get_msgdef(msgtype).fields:
        if kind == Nodetype.BASE:
            fields[name] = _scalar(sub[0])
        elif kind == Nodetype.NAME:
            fields[name] = st.deferred(lambda t=sub: message(store, t))
        else:
            fields[name] = _values(store, sub[0], sub[1] if kind == Nodetype.ARRAY else None)
    return st.builds(store.types[msgtype], **fields)


def flatten(store: Any, msgtype: str, msg: Any, ros1: bool, path: tuple[Any, ...] = ()) -> dict[tuple[Any, ...], Any]:
    """Every field of a deserialized message by the path ``vector`` keys its columns with.

    An empty ROS 2 message's placeholder byte is on the wire in CDR only (rosbags' ROS 1 code skips it):
    ``flatten`` leaves it out, and ``decode_batch`` of ROS 1 gives no column for it.
    """
    out: dict[tuple[Any, ...], Any] = {}
    for name, (kind, sub) in store.get_msgdef(msgtype).fields:
        if name == "structure_needs_at_least_one_member" and ros1:
            continue
        value, key = getattr(msg, name), (*path, name)
        inner = sub[0] if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE) else None
        if kind == Nodetype.NAME:
            out |= flatten(store, sub, value, ros1, key)
        elif inner is not None and inner[0] == Nodetype.NAME:
            for k, item in enumerate(value):
                out |= flatten(store, inner[1], item, ros1, (*key, k))
        else:
            out[key] = value
    return out


def _bits(v: Any) -> bytes:
    """The bytes of a value as the wire holds it (floats: their bit pattern; numpy arrays: their buffer)."""
    if isinstance(v, np.ndarray):
        return v.tobytes()
    if isinstance(v, float):
        return struct.pack("<d", v)
    return repr(v).encode()


def _same(got: Any, want: Any) -> bool:
    if isinstance(want, (str, list)):
        return bool(got == want)
    if isinstance(want, np.ndarray):
        return bool(got.dtype == want.dtype and got.tobytes() == want.tobytes())
    if isinstance(want, float):  # a float32 or float64 field: rosbags widens float32 to a Python float
        return _bits(float(got)) == _bits(want)
    return bool(type(want)(got) == want)


def _serialize(store: Any, msg: Any, msgtype: str, ser: str, little: bool) -> bytes:
    if ser == "ros1":
        return bytes(store.serialize_ros1(msg, msgtype))
    return bytes(store.serialize_cdr(msg, msgtype, little_endian=little))


def _deserialize(store: Any, data: bytes, msgtype: str, ser: str) -> Any:
    return store.deserialize_ros1(data, msgtype) if ser == "ros1" else store.deserialize_cdr(data, msgtype)


@pytest.mark.parametrize(("flavour", "ser", "little"), WIRES, ids=["ros1", "cdr-le", "cdr-be"])
@pytest.mark.parametrize("msgtype", TYPES)
@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_batch_decodes_as_rosbags(flavour: str, ser: str, little: bool, msgtype: str, data: st.DataObject) -> None:
    store = typestore(flavour)
    msgs = data.draw(st.lists(message(store, msgtype), min_size=1, max_size=6))
    # a batch of repeated layouts too: the same messages with other numbers are one group
    payloads = [_serialize(store, m, msgtype, ser, little) for m in msgs]
    got = decode_batch(store, msgtype, payloads, ser)
    covered = sorted([int(k) for pos, _ in got.groups for k in pos] + got.rest.tolist())
    assert covered == list(range(len(payloads)))
    assert got.rest.tolist() == []  # every message written by rosbags is decodable by its layout
    for pos, cols in got.groups:
        for row, k in enumerate(pos.tolist()):
            want = flatten(store, msgtype, _deserialize(store, payloads[k], msgtype, ser), ser == "ros1")
            mine = {path: (v if isinstance(v, (str, list)) else v[row]) for path, v in cols.items()}
            assert set(mine) == set(want)
            for path, value in want.items():
                assert _same(mine[path], value), (path, mine[path], value)


def test_one_layout_is_one_group() -> None:
    """Messages that differ only in their numbers share a layout: one group, one walk."""
    store = typestore("ros2")
    rng = np.random.default_rng(7)
    cls, hdr, t = (
        store.types[n] for n in ("sensor_msgs/msg/Range", "std_msgs/msg/Header", "builtin_interfaces/msg/Time")
    )
    msgs = [cls(hdr(t(k, 10 * k), "bow"), 0, 0.1, 0.2, 10.0, float(r)) for k, r in enumerate(rng.random(50))]
    payloads = [bytes(store.serialize_cdr(m, "sensor_msgs/msg/Range")) for m in msgs]
    got = decode_batch(store, "sensor_msgs/msg/Range", payloads, "cdr")
    assert len(got.groups) == 1 and got.rest.tolist() == []
    np.testing.assert_array_equal(got.groups[0][1][("range",)], np.array([m.range for m in msgs], dtype=np.float32))


def test_varying_layout_falls_back_counted() -> None:
    """A batch of more layouts than MAX_GROUPS: the first MAX_GROUPS decoded by layout, the rest counted."""
    store = typestore("ros1")
    cls, hdr, t = (
        store.types[n] for n in ("sensor_msgs/msg/Range", "std_msgs/msg/Header", "builtin_interfaces/msg/Time")
    )
    n = MAX_GROUPS + 5
    # frame ids of one length but different bytes: equal message lengths, different constant strings
    msgs = [cls(hdr(k, t(k, 0), f"f{k:03d}"), 0, 0.1, 0.2, 10.0, float(k)) for k in range(n)]
    payloads = [bytes(store.serialize_ros1(m, "sensor_msgs/msg/Range")) for m in msgs]
    before = COUNTERS.copy()
    got = decode_batch(store, "sensor_msgs/msg/Range", payloads, "ros1")
    assert len(got.groups) == MAX_GROUPS
    assert got.rest.tolist() == list(range(MAX_GROUPS, n))
    assert COUNTERS["fallback_batches"] - before["fallback_batches"] == 1
    assert COUNTERS["fallback_messages"] - before["fallback_messages"] == 5
    assert [c[("header", "frame_id")] for _, c in got.groups] == [f"f{k:03d}" for k in range(MAX_GROUPS)]


def test_damaged_message_left_to_rosbags() -> None:
    """A message cut short is not decoded by layout: it goes to the per-message path (which reports it)."""
    store = typestore("ros2")
    cls, hdr, t = (
        store.types[n] for n in ("sensor_msgs/msg/Range", "std_msgs/msg/Header", "builtin_interfaces/msg/Time")
    )
    payloads = [
        bytes(store.serialize_cdr(cls(hdr(t(k, 0), "bow"), 0, 0.1, 0.2, 10.0, 1.0), "sensor_msgs/msg/Range"))
        for k in range(4)
    ]
    payloads[2] = payloads[2][:-6]
    got = decode_batch(store, "sensor_msgs/msg/Range", payloads, "cdr")
    assert got.rest.tolist() == [2]
    assert sorted(int(k) for pos, _ in got.groups for k in pos) == [0, 1, 3]


def test_open_log_counts_the_fallback_and_the_table_is_what_was_written(tmp_path) -> None:
    """A real bag (written by rosbags) whose probe topic changes frame_id on every message.

    Every message has its own layout bytes, so past MAX_GROUPS per batch the rest goes to
    rosbags message by message: counted, and the ranges table still holds every value written.
    """
    from rosbags.rosbag1 import Writer

    store = typestore("ros1")
    cls, hdr, t = (
        store.types[n] for n in ("sensor_msgs/msg/Range", "std_msgs/msg/Header", "builtin_interfaces/msg/Time")
    )
    n = 3 * MAX_GROUPS
    bag = tmp_path / "frames.bag"
    t0 = 1_700_000_000
    with Writer(bag) as w:
        conn = w.add_connection("/sonar/bow_right", "sensor_msgs/msg/Range", typestore=store)
        for k in range(n):
            msg = cls(hdr(k, t(t0 + k, 0), f"probe_{k:04d}"), 0, 0.1, 0.25, 8.0, 1.0 + k / 8)
            w.write(conn, (t0 + k) * 1_000_000_000, bytes(store.serialize_ros1(msg, "sensor_msgs/msg/Range")))
    open_frames_counted(bag, n, t0)


def open_frames_counted(bag: Path, n: int, t0: int) -> MissionLog:
    """Open a bag of ``n`` bow_right Range messages whose frame_id changes every message
    (range 1 + k/8 m, stamped t0 + k s): past MAX_GROUPS layouts per batch the rest goes
    message by message, counted, and every value written is kept. Returns the log."""
    from uuvlab.logs import open_log

    before = COUNTERS.copy()
    log = open_log(bag, cache=False)
    assert COUNTERS["fallback_messages"] - before["fallback_messages"] == n - MAX_GROUPS
    assert COUNTERS["vector_messages"] - before["vector_messages"] == MAX_GROUPS
    r = log.ranges
    assert r["range_m"].tolist() == [1.0 + k / 8 for k in range(n)]  # exact in float32 and float64
    assert r["stamp_ns"].tolist() == [(t0 + k) * 1_000_000_000 for k in range(n)]
    assert set(r["probe"]) == {"bow_right"} and r["min_range_m"].tolist() == [0.25] * n
    return log
