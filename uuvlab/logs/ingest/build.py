"""``build_mission``: a ``RawLog`` read once into a MissionLog.

Every message's log time is kept (for ``seq`` and the per-topic
statistics); only the mapped topics are decoded, straight into row tuples
(``handlers``); each DataFrame is built once at the end, then the checks
(``checks``) add their findings.
"""

from __future__ import annotations

import gc
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from .. import columns
from ..errors import MissingTypeError, PathLike
from ..guess import guess_map, unit_of_type
from ..issues import NO_MESSAGES, LogIssue
from ..model import LogMeta, MissionLog
from ..readers.base import Connection, RawLog
from ..topicmap import FIXED, SignalSource, TopicMap
from ..units import NEWTONS
from .checks import (
    Failures,
    check_failures,
    check_promised,
    check_series,
    check_sweep,
    refuse_if_unreadable,
    topic_stats,
)
from .decode import Decoders, Deserializer, vector_of
from .handlers import CONVERT, Handler, Msg, Table, field_getter, finish, make_handler
from .intake import intake
from .timebase import align

#: What the loop does with one connection's messages: decode, then hand to the handler; None: skip.
Route = tuple[Deserializer, Handler] | None


def build_mission(
    raw: RawLog,
    topic_map: TopicMap | None,
    *,
    sha256: str,
    msg_dirs: Sequence[PathLike] = (),
    shown_path: Path | None = None,
    fmt: str | None = None,
) -> MissionLog:
    """Read every message of ``raw`` once and build its MissionLog.

    ``topic_map``: None guesses one from the log's topics (the contract
    first); ``shown_path`` and ``fmt`` name the log as the caller opened it
    (a zip's path, ``zip:<format>``).
    """
    # The build keeps hundreds of thousands of row tuples alive; the cyclic GC
    # would rescan them all every few thousand allocations (measured: 2.5x the
    # decode time on a one-hour log). Nothing here makes reference cycles.
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        return _build(raw, topic_map, sha256=sha256, msg_dirs=msg_dirs, shown_path=shown_path, fmt=fmt)
    finally:
        if was_enabled:
            gc.enable()


def settle_map(raw: RawLog, topic_map: TopicMap | None) -> TopicMap:
    """The map for this log, from the connections the reader knows up front.

    Every reader lists its connections before the messages (index, summary or
    a pre-pass): a given map is kept, with the topics the log lacks listed as
    missing; without one, the map is guessed from the topics and types.
    """
    if topic_map is None:
        return guess_map({c.topic: c.msgtype for c in raw.connections.values()})
    present = {c.topic for c in raw.connections.values()}
    missing = tuple(
        f"{s.signal}{' ' + s.probe if s.probe else ''}: {s.topic} not in the log"
        for s in topic_map.sources
        if s.topic not in present
    )
    return TopicMap(topic_map.sources, topic_map.guessed, missing)


class Router:
    """Per connection, the route of its messages, made the first time the loop meets it.

    A connection first seen mid-stream (a file without summary) is routed by
    the map settled up front: the map is not re-guessed once decoding began.
    What routing finds (a type without definition, a topic of the wrong type)
    is kept in ``issues``; the config texts seen are kept in ``config_texts``.
    """

    def __init__(self, raw: RawLog, chosen: TopicMap, decoders: Decoders, tables: dict[str, Table], path: Path) -> None:
        self._raw = raw
        self._decoders = decoders
        self._tables = tables
        self._path = path
        self.by_topic: dict[str, list[SignalSource]] = {}
        for s in chosen.sources:
            self.by_topic.setdefault(s.topic, []).append(s)
        self.routes: dict[int, Route] = {}
        self.issues: list[LogIssue] = []
        #: topic -> why its type cannot be decoded
        self.lost: dict[str, str] = {}
        self.config_texts: list[str] = []
        #: sources whose type has no header, and the log-time source each became; topic -> the time-base note
        self.restamped: dict[SignalSource, SignalSource] = {}
        self.headerless: dict[str, str] = {}
        #: foreign thruster commands, one (stamp, log time, file index, thruster 0-3 or -1: all, values) each
        self.thrust_parts: list[tuple[int, int, int, int, tuple[float, ...]]] = []

    def setup(self, cid: int) -> None:
        """Make the route of connection ``cid`` (None when it is not mapped or not decodable)."""
        conn = self._raw.connections.get(cid)
        srcs = self.by_topic.get(conn.topic, []) if conn else []
        if conn is None or not srcs:
            self.routes[cid] = None
            return
        des, why = self._decoders.make(conn)
        if des is None:
            self._lose(conn, srcs, why)
            self.routes[cid] = None
            return
        handlers = [self._handler(conn, self._stamped(conn, des, s)) for s in srcs if self._type_fits(conn, s)]
        self.routes[cid] = (des, _fan_out(handlers)) if handlers else None

    def _stamped(self, conn: Connection, des: Deserializer, s: SignalSource) -> SignalSource:
        """``s``, stamped with log time when its type has no header to take a stamp from.

        A map saying ``stamp = "header"`` (the default) for a headerless type
        (turtlesim/Pose, a bare Float64) would fail on every message; log time
        is the only clock such a message has, and the time base says so.
        """
        if s.stamp != "header" or s.signal == "config" or _has_header(des, conn.msgtype):
            return s
        moved = replace(s, stamp="log_time")
        self.restamped[s] = moved
        self.headerless[conn.topic] = f"{conn.msgtype} has no header stamp: log time used"
        return moved

    def _lose(self, conn: Connection, srcs: list[SignalSource], why: str) -> None:
        err = MissingTypeError(self._path, conn.topic, conn.msgtype or "?", why)
        lost = ", ".join(sorted({s.signal for s in srcs}))
        self.issues.append(LogIssue("missing-type", f"{err.problem}; signal(s) {lost} lost", conn.topic))
        self.lost[conn.topic] = why

    def _type_fits(self, conn: Connection, s: SignalSource) -> bool:
        want = FIXED.get(s.signal)
        if want and not s.foreign and conn.msgtype.replace("/msg/", "/") != want.replace("/msg/", "/"):
            self.issues.append(
                LogIssue("wrong-type", f"{s.signal} needs {want}, the topic has {conn.msgtype}", conn.topic)
            )
            return False
        return True

    def _handler(self, conn: Connection, s: SignalSource) -> Handler:
        if s.signal == "config":
            keep = self.config_texts.append
            return lambda msg, t, i: keep(msg.data)
        if s.signal == "thrusters" and s.foreign:
            return thrust_handler(s, self.thrust_parts.append)
        if s.signal == "ground_truth" and s.foreign:
            return pose_handler(s, self._tables["ground_truth"].rows.append)
        return make_handler(s, self._tables[s.signal])


def thrust_unit_of(chosen: TopicMap, raw: RawLog) -> str:
    """The unit of the thrusters table: the map's ``unit``, else the reader's word on the topic, else the type.

    A uuv_msgs/ThrusterCommand is the contract's newtons (DESIGN 3.3) unless
    the reader derived it from something else (ArduPilot's PWM: normalised
    commands); a foreign type's floats are of a unit nobody said.
    """
    srcs = chosen.for_signal("thrusters")
    given = next((s.unit for s in srcs if s.unit), "")
    if given:
        return given
    known = {raw.units[s.topic] for s in srcs if s.topic in raw.units}
    if len(known) == 1:
        return known.pop()
    if not srcs or all(not s.foreign for s in srcs):
        return NEWTONS
    types = {c.topic: c.msgtype for c in raw.connections.values()}
    by_type = {unit_of_type(types.get(s.topic, "")) for s in srcs}
    return by_type.pop() if len(by_type) == 1 and "" not in by_type else "unknown"


def _has_header(des: Deserializer, msgtype: str) -> bool:
    """Whether a decodable type has a top-level ``header`` (a type the layout view does not know: assume so)."""
    vector = vector_of(des)
    if vector is None:
        return True
    try:
        fields = vector[0].get_msgdef(msgtype).fields
    except KeyError:
        return True
    return any(name == "header" for name, _ in fields)


def restamped_map(chosen: TopicMap, restamped: dict[SignalSource, SignalSource]) -> TopicMap:
    """The map as read: the sources of headerless types with ``stamp = "log_time"`` (what a user's map should say)."""
    if not restamped:
        return chosen
    return replace(chosen, sources=tuple(restamped.get(s, s) for s in chosen.sources))


def _fan_out(handlers: list[Handler]) -> Handler:
    """One handler for a topic that feeds several signals (the common case, one, as it is)."""
    if len(handlers) == 1:
        return handlers[0]

    def fan_out(msg: Msg, t: int, i: int) -> None:
        for h in handlers:
            h(msg, t, i)

    return fan_out


def _build(
    raw: RawLog,
    topic_map: TopicMap | None,
    *,
    sha256: str,
    msg_dirs: Sequence[PathLike],
    shown_path: Path | None,
    fmt: str | None,
) -> MissionLog:
    path = shown_path or raw.path
    decoders = Decoders(msg_dirs)
    chosen = settle_map(raw, topic_map)
    tables = {name: Table(name) for name in columns.TABLES}
    router = Router(raw, chosen, decoders, tables, path)
    failures: Failures = {}
    lt, cid_of = intake(raw, router.routes, router.setup, failures)
    chosen = restamped_map(chosen, router.restamped)
    tables["thrusters"].rows += merge_thrusts(router.thrust_parts)
    n = len(lt)
    start_ns = int(lt.min()) if n else 0
    end_ns = int(lt.max()) if n else 0
    rank = _rank(lt)
    frames = {name: finish(tab, rank, start_ns) for name, tab in tables.items()}

    issues = raw.issues + router.issues  # reader findings first
    topics, counts = topic_stats(raw.connections, lt, cid_of, issues)
    check_promised(raw, counts, issues)
    check_failures(raw, failures, issues)
    if n == 0:
        issues.append(LogIssue("no-messages", NO_MESSAGES))
    elif not any(len(f) for f in frames.values()) and not router.config_texts:
        refuse_if_unreadable(path, raw, decoders, counts, router.lost)
    issues += [LogIssue("signal-missing", m) for m in chosen.missing]
    check_series(frames, issues, chosen)  # on the header stamps as recorded
    check_sweep(frames, issues, chosen)
    # one time axis for the whole log, on the built columns (DESIGN 2: t_s from the log's start)
    frames, base, start_ns, end_ns, found = align(frames, chosen, start_ns, end_ns, router.headerless)
    issues += found

    meta = LogMeta(
        path=str(path),
        format=fmt or raw.format,
        sha256=sha256,
        start_ns=start_ns,
        end_ns=end_ns,
        duration_s=(end_ns - start_ns) / 1e9,
        topics=topics,
        message_count=n,
        time_base=base.axis,
        time_note=base.note(),
        thrust_unit=thrust_unit_of(chosen, raw),
    )
    config = router.config_texts[-1] if router.config_texts else None
    return MissionLog(meta, frames, issues, config, chosen)


def _rank(lt: np.ndarray) -> np.ndarray:
    """seq of every message: its position in a stable sort by log time (ties in file order)."""
    rank = np.empty(len(lt), dtype=np.int64)
    rank[np.argsort(lt, kind="stable")] = np.arange(len(lt), dtype=np.int64)
    return rank


def _stamp_of(src: SignalSource) -> Callable[[Msg, int], int]:
    if src.stamp == "log_time":
        return lambda msg, t: t
    return lambda msg, t: msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def thrust_handler(src: SignalSource, add: Callable[[tuple[int, int, int, int, tuple[float, ...]]], None]) -> Handler:
    """A thruster command from a foreign type: one thruster's float (``thruster``) or an array of all four."""
    get, stamp, k = field_getter(src.field), _stamp_of(src), src.thruster - 1

    def h(msg: Msg, t: int, i: int) -> None:
        v = get(msg)
        add((stamp(msg, t), t, i, k, (float(v),) if k >= 0 else tuple(float(v[j]) for j in range(4))))

    return h


def merge_thrusts(parts: list[tuple[int, int, int, int, tuple[float, ...]]]) -> list[tuple[object, ...]]:
    """Rows of the thrusters table from foreign commands, in file order: per-thruster topics are
    merged, a row (the latest of each, stamped by the message completing it) each time all four
    thrusters have been heard since the last row."""
    rows: list[tuple[object, ...]] = []
    latest = [float("nan")] * 4
    fresh = [False] * 4
    nan = float("nan")
    for st, t, i, k, vals in sorted(parts, key=lambda p: p[2]):
        if k < 0:
            latest, fresh = list(vals), [True] * 4
        else:
            latest[k], fresh[k] = vals[0], True
        if all(fresh):
            rows.append((st, t, i, np.asarray(latest, dtype=np.float64), nan, False, False))
            fresh = [False] * 4
    return rows


def pose_handler(src: SignalSource, add: Callable[[tuple[object, ...]], None]) -> Handler:
    """Ground truth from a pose (``field`` names a geometry_msgs/Pose: position and ENU orientation)."""
    get, stamp, conv = field_getter(src.field), _stamp_of(src), CONVERT["enu_quat_to_heading"]
    nan = float("nan")

    def h(msg: Msg, t: int, i: int) -> None:
        pose = get(msg)
        p = pose.position
        add((stamp(msg, t), t, i, float(p.x), float(p.y), conv(pose.orientation), nan, nan, nan, nan, nan))

    return h
