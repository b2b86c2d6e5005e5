"""MissionLog: a log's signals as pandas tables (``columns.py``), its metadata and issues.

``build_mission`` walks a ``RawLog`` once: every message's log time is kept
(for ``seq`` and the per-topic statistics), only the mapped topics are
decoded, straight into column lists; each DataFrame is built once at the end.
"""

from __future__ import annotations

import gc
import math
import operator
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from uuvlab.onboard import PROBES, wrap360

from . import columns
from .decode import Decoders
from .errors import LogFormatError, MissingTypeError, PathLike
from .issues import LogIssue
from .model import LogMeta, MissionLog, TopicInfo, column_dtype, empty_table
from .readers.base import Connection, RawLog
from .topicmap import FIXED, SignalSource, TopicMap, guess_map

# --- field access and converters --------------------------------------------------

_INDEX = re.compile(r"^(.*)\[(\d+)\]$")


def field_getter(path: str) -> Callable[[Any], Any]:
    """A getter for a dotted field path with an optional trailing ``[i]`` index."""
    m = _INDEX.match(path)
    if m:
        inner, idx = field_getter(m.group(1)), int(m.group(2))
        return lambda msg: inner(msg)[idx]
    return operator.attrgetter(path)


def _quat_yaw(q: Any) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


CONVERT: dict[str, Callable[[Any], float]] = {
    "none": float,
    "rad_to_deg": lambda v: wrap360(math.degrees(float(v))),
    # ENU yaw: 0 = east, counter-clockwise; compass: 0 = north, clockwise
    "enu_yaw_deg_to_heading": lambda v: wrap360(90.0 - float(v)),
    "enu_yaw_rad_to_heading": lambda v: wrap360(90.0 - math.degrees(float(v))),
    "enu_quat_to_heading": lambda q: wrap360(90.0 - math.degrees(_quat_yaw(q))),
    # NED yaw: 0 = north, clockwise (already a compass heading)
    "ned_quat_to_heading": lambda q: wrap360(math.degrees(_quat_yaw(q))),
    # body frame x forward, y left, level: north lies at angle atan2(m_y, m_x) to the left of the bow
    "magnetic_field_to_heading": lambda m: wrap360(math.degrees(math.atan2(m.y, m.x))),
}


def _header_ns(msg: Any) -> int:
    s = msg.header.stamp
    return s.sec * 1_000_000_000 + s.nanosec


# --- the table builders -------------------------------------------------------------


_PLAN_FIELDS = (
    "alpha1_deg",
    "alpha2_deg",
    "alpha3_deg",
    "desired_heading_deg",
    "target_heading_deg",
    "lateral_offset_m",
    "status",
)
_THRUST_FIELDS = ("scale", "saturated", "yaw_saturated")
_FLAT = {sig: tuple(n for n in columns.TABLES[sig] if n not in columns.COMMON) for sig in ("control", "ground_truth")}
#: the order of the values in one row tuple, per table (after stamp_ns, log_time_ns, file index)
_LAYOUT = {
    "ranges": ("probe", "range_m", "min_range_m", "max_range_m"),
    "heading": ("heading_deg",),
    "target": ("heading_deg",),
    "plan": ("heading_stamp_ns", "_range_stamps", "_ranges") + _PLAN_FIELDS,
    "thrusters": ("_thrust",) + _THRUST_FIELDS,
    **_FLAT,
}


class _Table:
    """The rows of one MissionLog table being filled: one tuple per row, columns built at the end."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.rows: list[tuple] = []


Handler = Callable[[Any, int, int], None]


def _make_handler(src: SignalSource, table: _Table) -> Handler:
    """A function (msg, log_time_ns, file_index) -> None appending one message's row(s).

    One tuple per row keeps the per-message cost at one append; fixed-size
    arrays (ranges_m[4], thrust_n[4]) are kept whole and split at the end.
    """
    add = table.rows.append
    use_log_time = src.stamp == "log_time"
    sig = src.signal
    if sig == "ranges":
        get = field_getter(src.field or "range")
        gmin = field_getter(src.min_field) if src.min_field else None
        gmax = field_getter(src.max_field) if src.max_field else None
        cmin = math.nan if src.min_range_m is None else float(src.min_range_m)
        cmax = math.nan if src.max_range_m is None else float(src.max_range_m)
        if src.probe:
            p = src.probe
            if gmin and gmax and not use_log_time:

                def h_fast(msg: Any, t: int, i: int) -> None:
                    s = msg.header.stamp
                    add(
                        (
                            s.sec * 1_000_000_000 + s.nanosec,
                            t,
                            i,
                            p,
                            float(get(msg)),
                            float(gmin(msg)),
                            float(gmax(msg)),
                        )
                    )

                return h_fast

            def h(msg: Any, t: int, i: int) -> None:
                add(
                    (
                        t if use_log_time else _header_ns(msg),
                        t,
                        i,
                        p,
                        float(get(msg)),
                        float(gmin(msg)) if gmin else cmin,
                        float(gmax(msg)) if gmax else cmax,
                    )
                )

            return h
        probes = src.probes

        def h_all(msg: Any, t: int, i: int) -> None:
            arr = get(msg)
            lo = float(gmin(msg)) if gmin else cmin
            hi = float(gmax(msg)) if gmax else cmax
            st = t if use_log_time else _header_ns(msg)
            vals = [float(arr[k]) for k in range(len(probes))]
            for p, v in zip(probes, vals):
                add((st, t, i, p, v, lo, hi))

        return h_all
    if sig in ("heading", "target"):
        get = field_getter(src.field or "heading_deg")
        conv = CONVERT[src.convert]

        def hv(msg: Any, t: int, i: int) -> None:
            add((t if use_log_time else _header_ns(msg), t, i, conv(get(msg))))

        return hv
    if sig == "plan":
        get = operator.attrgetter("heading_stamp_ns", "range_stamps_ns", "ranges_m", *_PLAN_FIELDS)

        def hp(msg: Any, t: int, i: int) -> None:
            s = msg.header.stamp
            add((s.sec * 1_000_000_000 + s.nanosec, t, i) + get(msg))

        return hp
    if sig == "thrusters":
        get = operator.attrgetter("thrust_n", *_THRUST_FIELDS)
    elif sig in _FLAT:
        get = operator.attrgetter(*_FLAT[sig])
    else:
        raise AssertionError(sig)

    def hf(msg: Any, t: int, i: int) -> None:
        s = msg.header.stamp
        add((s.sec * 1_000_000_000 + s.nanosec, t, i) + get(msg))

    return hf


def _stack4(arrays: Sequence[Any], dtype: Any) -> np.ndarray:
    """n fixed-size arrays of 4 (numpy arrays or lists) as an (n, 4) array."""
    if arrays and isinstance(arrays[0], np.ndarray):
        return np.concatenate(arrays).astype(dtype, copy=False).reshape(-1, 4)
    return np.asarray(arrays, dtype=dtype).reshape(-1, 4)


def _finish(table: _Table, rank: np.ndarray, start_ns: int) -> pd.DataFrame:
    """Build the DataFrame once, sorted by seq."""
    n = len(table.rows)
    if n == 0:
        return empty_table(table.name)
    cols = list(zip(*table.rows))
    table.rows = []
    c: dict[str, Any] = dict(zip(("stamp_ns", "log_time_ns", "_idx") + _LAYOUT[table.name], cols))
    seq = rank[np.fromiter(c.pop("_idx"), dtype=np.int64, count=n)]
    if "_ranges" in c:
        rs = _stack4(c.pop("_range_stamps"), np.int64)
        rr = _stack4(c.pop("_ranges"), np.float64)
        for k, p in enumerate(PROBES):
            c[f"{p}_stamp_ns"] = rs[:, k]
            c[f"{p}_range_m"] = rr[:, k]
    if "_thrust" in c:
        th = _stack4(c.pop("_thrust"), np.float64)
        for k in range(4):
            c[f"t{k + 1}_n"] = th[:, k]
    stamp = np.fromiter(c["stamp_ns"], dtype=np.int64, count=n)
    data: dict[str, Any] = {}
    for col in columns.TABLES[table.name]:
        if col == "t_s":
            data[col] = (stamp - start_ns) / 1e9
        elif col == "seq":
            data[col] = seq
        elif col == "stamp_ns":
            data[col] = stamp
        else:
            dt = column_dtype(col)
            v = c[col]
            if dt == "str":
                data[col] = pd.Series(v, dtype="str")
            elif isinstance(v, np.ndarray):
                data[col] = v.astype(dt, copy=False)
            else:
                data[col] = np.fromiter(v, dtype=dt, count=n)
    df = pd.DataFrame(data)
    order = np.argsort(seq, kind="stable")
    if not np.array_equal(order, np.arange(n)):
        df = df.iloc[order].reset_index(drop=True)
    return df


def build_mission(
    raw: RawLog,
    topic_map: TopicMap | None,
    *,
    sha256: str,
    msg_dirs: Sequence[PathLike] = (),
    shown_path: Path | None = None,
    fmt: str | None = None,
) -> MissionLog:
    """Read every message of ``raw`` once and build its MissionLog."""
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
    issues: list[LogIssue] = []
    tables = {name: _Table(name) for name in columns.TABLES}
    config_texts: list[str] = []

    # the map is settled from the connections the reader knows up front (every
    # reader lists them before the messages: index, summary or a pre-pass)
    chosen: TopicMap | None = topic_map
    by_topic: dict[str, list[SignalSource]] = {}

    def settle_map() -> None:
        nonlocal chosen, by_topic
        if topic_map is None:
            chosen = guess_map({c.topic: c.msgtype for c in raw.connections.values()})
        else:
            present = {c.topic for c in raw.connections.values()}
            missing = tuple(
                f"{s.signal}{' ' + s.probe if s.probe else ''}: {s.topic} not in the log"
                for s in topic_map.sources
                if s.topic not in present
            )
            chosen = TopicMap(topic_map.sources, topic_map.guessed, missing)
        by_topic = {}
        for s in chosen.sources:
            by_topic.setdefault(s.topic, []).append(s)

    settle_map()
    # per connection: (deserializer, handler) or None (not mapped / undecodable)
    plan_of: dict[int, tuple[Callable[[bytes], Any], Handler] | None] = {}
    failures: dict[int, list[Any]] = {}  # cid -> [count, first error]
    lost: dict[str, str] = {}

    def setup(cid: int) -> None:
        # a connection first seen mid-stream (no summary) is mapped by the map
        # settled up front; the map is not re-guessed once decoding has begun
        conn = raw.connections.get(cid)
        srcs = by_topic.get(conn.topic, []) if conn else []
        if not srcs:
            plan_of[cid] = None
            return
        des, why = decoders.make(conn)
        if des is None:
            err = MissingTypeError(path, conn.topic, conn.msgtype or "?", why)
            issues.append(
                LogIssue(
                    "missing-type",
                    f"{err.problem}; signal(s) {', '.join(sorted({s.signal for s in srcs}))} lost",
                    conn.topic,
                )
            )
            lost[conn.topic] = why
            plan_of[cid] = None
            return
        hs: list[tuple[SignalSource, Handler]] = []
        for s in srcs:
            want = FIXED.get(s.signal)
            if want and conn.msgtype.replace("/msg/", "/") != want.replace("/msg/", "/"):
                issues.append(
                    LogIssue("wrong-type", f"{s.signal} needs {want}, the topic has {conn.msgtype}", conn.topic)
                )
                continue
            if s.signal == "config":
                hs.append((s, lambda msg, t, i: config_texts.append(msg.data)))
            else:
                hs.append((s, _make_handler(s, tables[s.signal])))
        if not hs:
            plan_of[cid] = None
        elif len(hs) == 1:
            plan_of[cid] = (des, hs[0][1])
        else:
            fns = [h for _, h in hs]

            def fan_out(msg: Any, t: int, i: int) -> None:
                for h in fns:
                    h(msg, t, i)

            plan_of[cid] = (des, fan_out)

    log_times: list[int] = []
    cids: list[int] = []
    lt_append, cid_append = log_times.append, cids.append
    _loop(raw, plan_of, setup, failures, lt_append, cid_append)
    lt = np.asarray(log_times, dtype=np.int64)
    n = len(lt)
    start_ns = int(lt.min()) if n else 0
    end_ns = int(lt.max()) if n else 0
    rank = _rank(lt)
    frames = {name: _finish(tab, rank, start_ns) for name, tab in tables.items()}
    assert chosen is not None
    ca = np.asarray(cids, dtype=np.int64)

    issues[:0] = raw.issues  # reader findings first
    topics, counts = _topic_stats(raw.connections, lt, ca, issues)
    _check_promised(raw, counts, issues)
    for cid, (count, err) in failures.items():
        c = raw.connections.get(cid)
        issues.append(
            LogIssue(
                "undecodable",
                f"{count} message(s) could not be decoded or mapped (first: {type(err).__name__}: {err})",
                c.topic if c else None,
            )
        )
    if n == 0:
        issues.append(LogIssue("no-messages", "the log holds no messages"))
    elif not any(len(f) for f in frames.values()) and not config_texts:
        _refuse_if_unreadable(path, raw, decoders, counts, lost)
    for m in chosen.missing:
        issues.append(LogIssue("signal-missing", m))

    _check_series(frames, issues, chosen)
    meta = LogMeta(
        path=str(path),
        format=fmt or raw.format,
        sha256=sha256,
        start_ns=start_ns,
        end_ns=end_ns,
        duration_s=(end_ns - start_ns) / 1e9,
        topics=topics,
        message_count=n,
    )
    return MissionLog(meta, frames, issues, config_texts[-1] if config_texts else None, chosen)


def _rank(lt: np.ndarray) -> np.ndarray:
    """seq of every message: its position in a stable sort by log time (ties in file order)."""
    rank = np.empty(len(lt), dtype=np.int64)
    rank[np.argsort(lt, kind="stable")] = np.arange(len(lt), dtype=np.int64)
    return rank


def _loop(
    raw: RawLog,
    plan_of: dict[int, Any],
    setup: Callable[[int], None],
    failures: dict[int, list[Any]],
    lt_append: Callable[[int], None],
    cid_append: Callable[[int], None],
) -> None:
    """The per-message loop: keep every log time, decode and dispatch the mapped topics."""
    i = 0
    for cid, t, data in raw.iterate():
        lt_append(t)
        cid_append(cid)
        try:
            p = plan_of[cid]
        except KeyError:
            setup(cid)
            p = plan_of[cid]
        if p is not None:
            try:
                p[1](p[0](data), t, i)
            except Exception as err:  # noqa: BLE001 - third-party decoders raise anything on bad bytes
                _fail(failures, cid, err)
        i += 1


def _fail(failures: dict[int, list[Any]], cid: int, err: BaseException) -> None:
    f = failures.setdefault(cid, [0, err])
    f[0] += 1


def _topic_stats(
    conns: dict[int, Connection], lt: np.ndarray, ca: np.ndarray, issues: list[LogIssue]
) -> tuple[tuple[TopicInfo, ...], dict[str, int]]:
    """TopicInfo per topic, and gap findings on log time."""
    by_topic: dict[str, list[int]] = {}
    for cid, c in conns.items():
        by_topic.setdefault(c.topic, []).append(cid)
    # one sort by (topic, log time) instead of a mask and a sort per topic
    topic_ids = {t: k for k, t in enumerate(sorted(by_topic))}
    lut = np.full(int(ca.max()) + 1 if len(ca) else 1, -1, dtype=np.int64)
    for topic, cids in by_topic.items():
        for cid in cids:
            if 0 <= cid < len(lut):
                lut[cid] = topic_ids[topic]
    tid = lut[ca] if len(ca) else ca
    order = np.lexsort((lt, tid))
    st, sl = tid[order], lt[order]
    bounds = np.searchsorted(st, np.arange(len(topic_ids) + 1))
    t0 = int(lt.min()) if len(lt) else 0
    infos: list[TopicInfo] = []
    counts: dict[str, int] = {}
    for topic, k in topic_ids.items():
        ts = sl[bounds[k] : bounds[k + 1]]
        n = int(len(ts))
        counts[topic] = n
        rate = 0.0
        if n >= 2:
            span = (int(ts[-1]) - int(ts[0])) / 1e9
            rate = (n - 1) / span if span > 0 else 0.0
            if n >= 10:
                dt = np.diff(ts)
                med = float(np.median(dt))
                limit = max(5.0 * med, 0.2e9)
                gaps = dt[dt > limit]
                if len(gaps):
                    j = int(np.argmax(dt))
                    issues.append(
                        LogIssue(
                            "gap",
                            f"{len(gaps)} gap(s) in log time longer than {limit / 1e9:.3g} s "
                            f"(typical period {med / 1e9:.3g} s); longest {dt[j] / 1e9:.3f} s after "
                            f"{(int(ts[j]) - t0) / 1e9:.3f} s",
                            topic,
                        )
                    )
        infos.append(TopicInfo(topic, conns[by_topic[topic][0]].msgtype, n, rate))
    return tuple(infos), counts


def _check_promised(raw: RawLog, counts: dict[str, int], issues: list[LogIssue]) -> None:
    for topic, want in sorted(raw.promised.items()):
        have = counts.get(topic, 0)
        if have < want:
            where = "" if topic in counts else " (the storage has no such topic)"
            issues.append(
                LogIssue(
                    "fewer-messages",
                    f"read {have} of the {want} messages the index/metadata "
                    f"promises{where}: {want - have} stored messages were not read",
                    topic,
                )
            )
        elif have > want:
            issues.append(LogIssue("more-messages", f"read {have} messages, the index/metadata promises {want}", topic))


def _refuse_if_unreadable(
    path: Path, raw: RawLog, decoders: Decoders, counts: dict[str, int], lost: dict[str, str]
) -> None:
    """A log with messages of which nothing at all can be decoded is an error, not an empty result."""
    reasons: list[tuple[Connection, str]] = []
    for c in raw.connections.values():
        if counts.get(c.topic, 0) == 0:
            continue
        if c.topic in lost:
            reasons.append((c, lost[c.topic]))
            continue
        des, why = decoders.make(c)
        if des is not None:
            return  # something is readable: the empty signals are reported as missing
        reasons.append((c, why))
    if not reasons:
        return
    c, why = reasons[0]
    more = f" (and {len(reasons) - 1} more topic(s))" if len(reasons) > 1 else ""
    if "serialization" in why:
        raise LogFormatError(path, f"no topic can be decoded: topic {c.topic}: {why}{more}")
    raise MissingTypeError(path, c.topic, c.msgtype or "?", f"no topic can be decoded{more}")


def _check_series(frames: dict[str, pd.DataFrame], issues: list[LogIssue], chosen: TopicMap) -> None:
    """Non-monotonic and duplicate header stamps, per topic."""
    topic_of = {s.signal if s.signal != "ranges" else f"ranges:{s.probe}": s.topic for s in chosen.sources}
    groups: list[tuple[str, np.ndarray]] = []
    for name, df in frames.items():
        if df.empty:
            continue
        if name == "ranges":
            for p, g in df.groupby("probe", sort=False):
                groups.append((topic_of.get(f"ranges:{p}", f"ranges {p}"), g["stamp_ns"].to_numpy()))
        else:
            groups.append((topic_of.get(name, name), df["stamp_ns"].to_numpy()))
    for topic, st in groups:
        if len(st) < 2:
            continue
        d = np.diff(st)
        back, dup = int((d < 0).sum()), int((d == 0).sum())
        if back:
            issues.append(LogIssue("non-monotonic", f"{back} header stamp(s) earlier than the one before", topic))
        if dup:
            issues.append(
                LogIssue("duplicate", f"{dup} message(s) with the same header stamp as the one before", topic)
            )
