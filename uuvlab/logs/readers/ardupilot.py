"""ArduPilot logs (DataFlash ``.BIN``, MAVLink ``.tlog``) as a RawLog, through pymavlink.

pymavlink is the parser ArduPilot maintains for exactly these formats; the two
format readers (``dataflash``, ``tlog``) turn its messages into ``Record``s.
Here the records become what every other reader hands the build: one
connection per message type (topic ``/<NAME>``, type ``ardupilot/msg/<NAME>``,
a ROS 1 definition embedded: ``std_msgs/Header header`` stamped with the
record's time, then its numeric fields as float64 and its text fields as
string) and ROS 1 serialised messages. So the build, the topic maps and the
checks read an ArduPilot log as they read a bag, and a map can name
``topic = "/ATT"``, ``field = "DesYaw"``. The contract topics ArduSub's
built-in map provides (``uuvlab.logs.ardusub.DERIVED``) follow each source
record as further messages.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from keyword import iskeyword
from pathlib import Path

from ..ardusub import DERIVED, THRUST_UNITS_BY_TOPIC, Derivation, thruster_command
from ..issues import LogIssue
from .base import Connection, RawLog, RawMessageTuple, salvage

_HEADER_DEF = "=" * 80 + "\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n"
_HEAD = struct.Struct("<III")
_EMPTY_FRAME = b"\0\0\0\0"
_LEN = struct.Struct("<I")
_HEADING = struct.Struct("<d")
_THRUST = struct.Struct("<4dd??")
#: a record whose time jumps further than this from the previous one has a damaged time field
MAX_JUMP_NS = 3600 * 1_000_000_000
#: a time (ns) at or past this is damaged: it does not fit the int64 every time column is
MAX_TIME_NS = 1 << 63


def finite_ints(values: Iterable[float]) -> tuple[int, ...]:
    """The distinct whole values among ``values``, sorted; NaN and infinities (damage) left out."""
    return tuple(sorted({int(v) for v in values if math.isfinite(v)}))


def without_infinities(nums: tuple[float, ...]) -> tuple[tuple[float, ...], int]:
    """``nums`` with every infinity made NaN, and how many there were.

    An infinity in a record whose CRC holds is what the vehicle logged: data, kept as a
    missing value (NaN, which every table already holds for a missing reading), never a
    reason to stop reading the rest of the file.
    """
    kept = tuple(v if v - v == 0.0 or v != v else math.nan for v in nums)
    return kept, sum(1 for v in nums if v in (math.inf, -math.inf))


@dataclass(frozen=True)
class Schema:
    """The fields of one ArduPilot message type as uuvlab exposes them: numbers first, then texts."""

    name: str
    numbers: tuple[str, ...]
    texts: tuple[str, ...] = ()

    @property
    def msgtype(self) -> str:
        """The ROS-style type name of the message type."""
        return f"ardupilot/msg/{self.name}"

    def msgdef(self) -> str:
        """The ROS 1 definition (``std_msgs/Header`` embedded) of the encoded messages."""
        body = [f"float64 {field_name(n)}" for n in self.numbers] + [f"string {field_name(n)}" for n in self.texts]
        return "std_msgs/Header header\n" + "".join(line + "\n" for line in body) + _HEADER_DEF


def field_name(name: str) -> str:
    """A log's field name as a message field (names Python cannot take get a trailing ``_``)."""
    clean = "".join(c if c.isalnum() or c == "_" else "_" for c in name) or "_"
    if clean[0].isdigit() or iskeyword(clean) or clean == "header":
        clean += "_"
    return clean


#: one record: type name, stamp (ns), log time (ns), numeric values (schema order), text values,
#: MAVLink source component (0 in DataFlash)
Record = tuple[str, int, int, tuple[float, ...], tuple[str, ...], int]


def _stamp(t_ns: int) -> bytes:
    t = max(0, t_ns)
    return _HEAD.pack(0, t // 1_000_000_000 & 0xFFFFFFFF, t % 1_000_000_000) + _EMPTY_FRAME


def encode(schema: Schema, t_ns: int, numbers: tuple[float, ...], texts: tuple[str, ...]) -> bytes:
    """One record as a ROS 1 message of ``schema.msgdef()``."""
    out = _stamp(t_ns) + struct.pack(f"<{len(numbers)}d", *numbers)
    for s in texts:
        b = s.encode("utf-8", "replace")
        out += _LEN.pack(len(b)) + b
    return out


#: (stamp, numbers) -> (connection id, encoded message) of a derived topic, or None
_Derive = Callable[[int, tuple[float, ...]], tuple[int, bytes] | None]
_RANGE = struct.Struct("<Bffff")  # radiation_type, field_of_view, min_range, max_range, range
_TYPES = {
    "heading": "uuv_msgs/msg/Heading",
    "thrusters": "uuv_msgs/msg/ThrusterCommand",
    "range": "sensor_msgs/msg/Range",
}


def _deriver(d: Derivation, schema: Schema, cids: dict[int, int]) -> _Derive:
    """The encoder of a derived message from one source record (``cids``: instance -> connection id)."""
    idx = [schema.numbers.index(f) for f in d.fields]
    if d.kind == "heading":
        k, conv, cid = idx[0], d.convert, cids[0]

        def heading(t: int, nums: tuple[float, ...]) -> tuple[int, bytes] | None:
            v = nums[k]
            return None if math.isnan(v) else (cid, _stamp(t) + _HEADING.pack(conv(v)))

        return heading
    if d.kind == "range":
        inst = schema.numbers.index(d.instance) if d.instance in schema.numbers else -1
        sc, nan = d.scale, math.nan

        def rng(t: int, nums: tuple[float, ...]) -> tuple[int, bytes] | None:
            which = nums[inst] if inst >= 0 else 0.0
            cid = cids.get(int(which)) if math.isfinite(which) else None
            if cid is None:
                return None
            lo, hi = (nums[idx[1]] * sc, nums[idx[2]] * sc) if len(idx) == 3 else (nan, nan)
            return cid, _stamp(t) + _RANGE.pack(0, 0.0, lo, hi, nums[idx[0]] * sc)

        return rng
    cid = cids[0]

    def thrusters(t: int, nums: tuple[float, ...]) -> tuple[int, bytes] | None:
        cmds, saturated = thruster_command(tuple(nums[i] for i in idx))
        return cid, _stamp(t) + _THRUST.pack(*cmds, 1.0, saturated, False)

    return thrusters


@dataclass(frozen=True)
class Source:
    """What a format reader found up front: the message types present, and the records on demand."""

    path: Path
    format: str
    schemas: dict[str, Schema]
    records: Callable[[list[LogIssue]], Iterator[Record]]
    close: Callable[[], None] = lambda: None
    #: per message type with several sensors (``Derivation.instance``), the instances present
    instances: dict[str, tuple[int, ...]] = field(default_factory=dict)


def as_rawlog(src: Source) -> RawLog:
    """The RawLog of an ArduPilot source: a connection per message type, then the derived contract topics."""
    conns: dict[int, Connection] = {}
    cid_of: dict[str, int] = {}
    for name in sorted(src.schemas):
        s = src.schemas[name]
        cid_of[name] = len(conns)
        conns[len(conns)] = Connection(len(conns), f"/{name}", s.msgtype, s.msgdef(), "msg", "ros1")
    derived: dict[str, list[tuple[int, _Derive]]] = {}
    for d in DERIVED[src.format]:
        schema = src.schemas.get(d.source)
        if schema is None or not all(f in schema.numbers for f in d.fields):
            continue
        cids: dict[int, int] = {}
        for inst in src.instances.get(d.source, (0,)) if d.kind == "range" else (0,):
            cids[inst] = cid = len(conns)
            topic = f"{d.topic}/{inst}" if d.kind == "range" else d.topic
            conns[cid] = Connection(cid, topic, _TYPES[d.kind], "", "", "ros1")
        derived.setdefault(d.source, []).append((d.component, _deriver(d, schema, cids)))
    raw = RawLog(src.path, src.format, conns, lambda: iter(()), closers=[src.close], units=dict(THRUST_UNITS_BY_TOPIC))
    raw.iterate = lambda: _iterate(src, raw.issues, cid_of, derived)
    return raw


def _iterate(
    src: Source, issues: list[LogIssue], cid_of: dict[str, int], derived: dict[str, list[tuple[int, _Derive]]]
) -> Iterator[RawMessageTuple]:
    """Every record as a message of its type, each followed by the contract messages made from it."""
    read = infinite = 0
    schemas = src.schemas
    stray: dict[str, int] = {}
    inf = math.inf
    try:
        for name, st, t, nums, texts, comp in src.records(issues):
            cid = cid_of.get(name)
            if cid is None:  # a type first defined after damage the index stopped at
                stray[name] = stray.get(name, 0) + 1
                continue
            read += 1
            if inf in nums or -inf in nums:
                nums, k = without_infinities(nums)
                infinite += k
            yield cid, t, encode(schemas[name], st, nums, texts)
            for want, fn in derived.get(name, ()):
                if want and comp != want:
                    continue
                out = fn(st, nums)
                if out is not None:
                    yield out[0], t, out[1]
    except Exception as err:  # noqa: BLE001 - pymavlink raises anything on damaged bytes (AttributeError, struct.error...)
        salvage(src.path, issues, read, err, "mid-file")
    if infinite:
        issues.append(LogIssue("bad-data", f"{infinite} infinite values in {src.format} records: kept as NaN"))
    if stray:
        shown = ", ".join(f"{k} ({v})" for k, v in sorted(stray.items()))
        issues.append(LogIssue("salvaged", f"messages of types the file's index did not list were dropped: {shown}"))


__all__ = [
    "Schema",
    "Source",
    "Record",
    "as_rawlog",
    "encode",
    "field_name",
    "finite_ints",
    "without_infinities",
    "MAX_JUMP_NS",
    "MAX_TIME_NS",
]
