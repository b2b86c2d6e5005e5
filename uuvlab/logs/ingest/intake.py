"""The message intake of ``build_mission``: every log time kept, the mapped topics decoded in batches.

A connection whose route is one signal handler over a rosbags deserializer
(the common case) is batched: its payloads are kept, and every ``WINDOW``
messages (and at the end) decoded at once by layout (``vector``), the rows
going to the table as column chunks (``handlers.Table.chunks``). What the
layout decoder leaves (a message whose layout differs, a damaged one) and
every other route (a topic feeding several signals, the config text, a
converter with no column form) take the per-message path, rosbags'
deserializer and the handler, as before; decoding failures are counted per
connection either way (``checks.check_failures``).
"""

from __future__ import annotations

import math
from array import array
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from .. import columns
from .decode import vector_of
from .handlers import CONVERT, LAYOUT, Table, spec_of
from .vector import COUNTERS, Grouped, Joined, Listed, Path, decode

if TYPE_CHECKING:
    from ..readers.base import RawLog
    from ..topicmap import SignalSource
    from .checks import Failures

#: Messages read between two decodings of what is pending (bounds the payloads held at once).
WINDOW = 1 << 15
_MASK = WINDOW - 1
Route = Any  # build.Route: (deserializer, handler) or None
Chunk = dict[str, Any]
#: Payload bytes the batched intake holds (joined) at most before it decodes them (and every ``WINDOW`` messages).
HELD_BYTES = 8 << 20
#: A batch of messages as columns: connection ids, log times, payloads (file order, equal lengths).
Columns = tuple[list[int], list[int], list[bytes]]


@runtime_checkable
class Batched(Protocol):
    """A ``RawLog.iterate`` that can also hand out its messages as columns (rosbag2's sqlite3)."""

    def batches(self) -> Iterator[Columns]:
        """The messages of ``iterate()``, the same and in the same order, as batches of columns."""
        ...


def intake(
    raw: RawLog, routes: dict[int, Route], setup: Callable[[int], None], failures: Failures
) -> tuple[np.ndarray, np.ndarray]:
    """Read every message of ``raw``: (log times, connection ids) in file order; the tables filled.

    The loop does the least per message: a batched connection's payload is
    one list append (its file index and log time are found again from the
    connection ids when the window is decoded), every other route is called
    as the per-message path always was. A reader that hands out lists of
    rows (``Batched``) is taken a window at a time (``_intake_batches``).
    """
    if isinstance(raw.iterate, Batched):
        return _intake_batches(raw.iterate.batches(), routes, setup, failures)
    lt, cids = array("q"), array("q")
    lt_append, cid_append = lt.append, cids.append
    pending: dict[int, _Pending] = {}
    batched: dict[int, Callable[[bytes], None]] = {}
    other: dict[int, Route] = {}
    window = _Window(lt, cids, pending, failures)
    for i, (cid, t, data) in enumerate(raw.iterate()):
        lt_append(t)
        cid_append(cid)
        add = batched.get(cid)
        if add is not None:
            add(data)
            if not i & _MASK:
                window.decode(i + 1)
            continue
        if cid not in other:
            if cid not in routes:
                setup(cid)
            p = _Pending.of(routes[cid])
            if p is not None:
                pending[cid] = p
                add = batched[cid] = p.data.append
                add(data)
                continue
            other[cid] = routes[cid]
        route = other[cid]
        if route is not None:
            try:
                route[1](route[0](data), t, i)
            except Exception as err:  # noqa: BLE001 - third-party decoders raise anything on bad bytes
                _fail(failures, cid, err)
    window.decode(len(lt))
    return np.frombuffer(lt, dtype=np.int64), np.frombuffer(cids, dtype=np.int64)


def _fail(failures: Failures, cid: int, err: BaseException) -> None:
    count, first = failures.get(cid, (0, err))
    failures[cid] = (count + 1, first)


def _intake_batches(
    batches: Iterator[Columns], routes: dict[int, Route], setup: Callable[[int], None], failures: Failures
) -> tuple[np.ndarray, np.ndarray]:
    """``intake`` over batches of columns: the same calls as the per-message loop makes, grouped.

    Each batched connection's payloads of a batch are joined at once and
    held; every ``WINDOW`` messages (or ``HELD_BYTES`` held) what is held is
    decoded (``vector.Joined``). The per-message routes are called in file
    order, batch by batch.
    """
    # one growing block each (as the per-message loop keeps them): hundreds of small arrays joined at
    # the end would leave the heap holed under the tables built next (measured: +8 MB peak RSS)
    lt, cids = array("q"), array("q")
    plan = _Plan(routes, setup)
    base = 0
    for cid_of, t_of, data in batches:
        n = len(cid_of)
        c = np.fromiter(cid_of, dtype=np.int64, count=n)
        t = np.fromiter(t_of, dtype=np.int64, count=n)
        lt.frombytes(t.tobytes())  # bytes copied (array.extend would convert every int: 50 ms an hour)
        cids.frombytes(c.tobytes())
        per_message = plan.take(c, t, data, base, failures)
        if per_message:
            for k in np.flatnonzero(np.isin(c, per_message)).tolist():
                route = routes[cid_of[k]]
                try:
                    route[1](route[0](data[k]), t_of[k], base + k)
                except Exception as err:  # noqa: BLE001 - third-party decoders raise anything on bad bytes
                    _fail(failures, cid_of[k], err)
        base += n
    plan.flush_all(failures)
    return np.frombuffer(lt, dtype=np.int64), np.frombuffer(cids, dtype=np.int64)


class _Plan:
    """Per connection, how the batched intake hands its messages out: a ``_Pending``, per message, or not at all."""

    def __init__(self, routes: dict[int, Route], setup: Callable[[int], None]) -> None:
        self.routes, self.setup = routes, setup
        self.pending: dict[int, _Pending | None] = {}
        #: payload bytes held, and the file index of the first message not yet decoded
        self.held = self.since = 0

    def take(self, c: np.ndarray, t: np.ndarray, data: list[bytes], base: int, failures: Failures) -> list[int]:
        """Hold the batch's payloads of batched connections (decoding those full); the ids that go per message.

        Connections are set up in the order the file first holds them, as the
        per-message loop does (the router's findings keep that order).
        """
        lengths: np.ndarray | None = None
        per_message: list[int] = []
        for cid in self._ids(c):
            if cid not in self.pending:
                if cid not in self.routes:
                    self.setup(cid)
                self.pending[cid] = _Pending.of(self.routes[cid])
            p = self.pending[cid]
            if p is None:
                if self.routes[cid] is not None:
                    per_message.append(cid)
                continue
            if lengths is None:
                lengths = np.fromiter(map(len, data), dtype=np.int64, count=len(data))
            pos = np.flatnonzero(c == cid)
            self.held += p.hold(b"".join(map(data.__getitem__, pos.tolist())), lengths[pos], pos + base, t[pos])
        if self.held >= HELD_BYTES or base + len(c) - self.since >= WINDOW:
            self.flush_all(failures)
            self.since = base + len(c)
        return per_message

    def _ids(self, c: np.ndarray) -> list[int]:
        """The connection ids of a batch; in the order the file first holds them when one is new."""
        if len(c) and c.min() >= 0 and c.max() < 1 << 16:  # readers number connections 1, 2, ...: a count is cheap
            ids: list[int] = np.flatnonzero(np.bincount(c)).tolist()
            if all(cid in self.pending for cid in ids):
                return ids
        found, first = np.unique(c, return_index=True)
        return found[np.argsort(first)].tolist()  # type: ignore[no-any-return]

    def flush_all(self, failures: Failures) -> None:
        """Decode what every connection still holds."""
        for cid, p in self.pending.items():
            if p is not None:
                p.flush_held(cid, failures)
        self.held = 0


class _Window:
    """Decodes the payloads pending since the last window, finding their file index and log time."""

    def __init__(self, lt: array[int], cids: array[int], pending: dict[int, _Pending], failures: Failures) -> None:
        self.lt, self.cids, self.pending, self.failures = lt, cids, pending, failures
        self.start = 0

    def decode(self, upto: int) -> None:
        """Decode every pending payload of the messages ``start..upto`` (the arrays must not be held on to)."""
        lo, n = self.start, upto - self.start
        if n <= 0:
            return
        # copies: a view would keep the arrays from growing
        c = np.frombuffer(self.cids, np.int64, count=n, offset=8 * lo).copy()
        t = np.frombuffer(self.lt, np.int64, count=n, offset=8 * lo).copy()
        for cid, p in self.pending.items():
            if p.data:
                pos = np.flatnonzero(c == cid)
                if len(pos) != len(p.data):
                    raise AssertionError(f"connection {cid}: {len(p.data)} payloads for {len(pos)} messages")
                p.flush(cid, Listed(p.data), pos + lo, t[pos], self.failures)
                p.data.clear()
        self.start = upto


class _Pending:
    """The undecoded payloads of one batched connection."""

    def __init__(self, route: Route, vector: tuple[Any, str, str], spec: tuple[SignalSource, Table]) -> None:
        self.route = route
        self.store, self.msgtype, self.flavour = vector
        self.src, self.table = spec
        self.data: list[bytes] = []
        #: the batched intake's held payloads (joined per batch), lengths, file indices, log times
        self.held: tuple[list[bytes], list[np.ndarray], list[np.ndarray], list[np.ndarray]] = ([], [], [], [])
        self.held_count = 0

    @classmethod
    def of(cls, route: Route) -> _Pending | None:
        """A batch for ``route`` when it can be decoded by layout, else None (the per-message path)."""
        if route is None:
            return None
        vector, spec = vector_of(route[0]), spec_of(route[1])
        if vector is None or spec is None or not _extractable(spec[0]):
            COUNTERS["per_message_routes"] += 1
            return None
        return cls(route, vector, spec)

    def hold(self, blob: bytes, lengths: np.ndarray, index: np.ndarray, times: np.ndarray) -> int:
        """Keep some payloads (joined) for the next ``flush_held``; their bytes."""
        blobs, held_lengths, held_index, held_times = self.held
        blobs.append(blob)
        held_lengths.append(lengths)
        held_index.append(index)
        held_times.append(times)
        self.held_count += len(lengths)
        return len(blob)

    def flush_held(self, cid: int, failures: Failures) -> None:
        """Decode what ``hold`` kept."""
        if self.held_count:
            blobs, lengths, index, times = self.held
            payloads = Joined(b"".join(blobs), np.concatenate(lengths))
            self.flush(cid, payloads, np.concatenate(index), np.concatenate(times), failures)
            self.held = ([], [], [], [])
            self.held_count = 0

    def flush(
        self, cid: int, payloads: Listed | Joined, index: np.ndarray, times: np.ndarray, failures: Failures
    ) -> None:
        """Decode ``payloads`` (file indices ``index``, log times ``times``): groups as column chunks,
        the rest message by message."""
        got: Grouped = decode(self.store, self.msgtype, payloads, self.flavour)
        for pos, cols in got.groups:
            chunk = extract(self.src, cols, times[pos], index[pos])
            if chunk is None:  # a field the map names is not where the column form looks: per message
                COUNTERS["fallback_messages"] += len(pos)
                got.rest = np.concatenate([got.rest, pos])
            else:
                self.table.chunks.append(chunk)
        des, handler = self.route
        for k in np.sort(got.rest).tolist():
            try:
                handler(des(payloads.one(k)), int(times[k]), int(index[k]))
            except Exception as err:  # noqa: BLE001 - third-party decoders raise anything on bad bytes
                _fail(failures, cid, err)


#: Converters with a column form (quaternions and magnetic fields go message by message).
_COLUMN_CONVERT = {"none", "rad_to_deg", "enu_yaw_deg_to_heading", "enu_yaw_rad_to_heading"}


def _extractable(src: SignalSource) -> bool:
    if src.signal == "config":
        return False
    if src.signal in ("heading", "target"):
        return src.convert in _COLUMN_CONVERT
    return True


def _path(text: str) -> tuple[Path, int | None]:
    """A field path ``a.b`` or ``a.b[3]`` as a column key and the element index."""
    if text.endswith("]") and "[" in text:
        inner, idx = text[:-1].rsplit("[", 1)
        return tuple(inner.split(".")), int(idx)
    return tuple(text.split(".")), None


def _get(cols: dict[Path, Any], text: str) -> Any:
    """The column of field path ``text`` (None when the layout has no such numeric field)."""
    key, idx = _path(text)
    col = cols.get(key)
    if not isinstance(col, np.ndarray):
        return None
    if idx is None:
        return col
    return col[:, idx] if col.ndim == 2 and idx < col.shape[1] else None


def _stamp(cols: dict[Path, Any]) -> Any:
    sec, nsec = cols.get(("header", "stamp", "sec")), cols.get(("header", "stamp", "nanosec"))
    if not isinstance(sec, np.ndarray) or not isinstance(nsec, np.ndarray) or sec.ndim != 1:
        return None
    return sec.astype(np.int64) * 1_000_000_000 + nsec.astype(np.int64)


def extract(src: SignalSource, cols: dict[Path, Any], times: np.ndarray, index: np.ndarray) -> Chunk | None:
    """The rows one group of messages gives ``src``'s table, as columns (``handlers.finish`` merges them).

    The same values the per-message handler appends, computed on columns:
    floats widened from the field's type, stamps as sec * 1e9 + nanosec.
    None when a field is not a numeric column of this layout.
    """
    stamp = times if src.stamp == "log_time" else _stamp(cols)
    if stamp is None:
        return None
    n = len(times)
    head: Chunk = {"stamp_ns": stamp, "log_time_ns": times, "_idx": index}
    if src.signal == "ranges":
        return _ranges(src, cols, head, n)
    if src.signal in ("heading", "target"):
        v = _get(cols, src.field or "heading_deg")
        if v is None or v.ndim != 1:
            return None
        if src.convert == "none":
            return {**head, "heading_deg": v.astype(np.float64)}
        conv = CONVERT[src.convert]
        return {**head, "heading_deg": np.fromiter(map(conv, v.tolist()), dtype=np.float64, count=n)}
    out = dict(head)
    added_later = columns.ADDED_LATER.get(src.signal, {})
    for name in LAYOUT[src.signal]:
        col = cols.get((name,))
        if col is None and name in added_later:
            col = added_later[name]  # a message recorded before the field existed
            col = (
                col if isinstance(col, str) else np.full(n, col, dtype=np.int64 if isinstance(col, int) else np.float64)
            )
        if isinstance(col, np.ndarray):
            out[name] = col
        elif isinstance(col, str) and name in columns.STR_COLUMNS:
            out[name] = [col] * n
        else:
            return None
    return out


def _ranges(src: SignalSource, cols: dict[Path, Any], head: Chunk, n: int) -> Chunk | None:
    v = _get(cols, src.field or "range")
    lo = _get(cols, src.min_field) if src.min_field else np.full(n, _const(src.min_range_m))
    hi = _get(cols, src.max_field) if src.max_field else np.full(n, _const(src.max_range_m))
    if v is None or lo is None or hi is None or lo.ndim != 1 or hi.ndim != 1:
        return None
    if src.probe:
        if v.ndim != 1:
            return None
        return {
            **head,
            "probe": [src.probe] * n,
            "range_m": v.astype(np.float64),
            "min_range_m": lo.astype(np.float64),
            "max_range_m": hi.astype(np.float64),
        }
    k = len(src.probes)
    if v.ndim != 2 or v.shape[1] < k:
        return None
    rep = {name: np.repeat(col, k) for name, col in head.items()}
    vals = v[:, :k].astype(np.float64).reshape(-1)
    return {
        **rep,
        "probe": list(src.probes) * n,
        "range_m": vals,
        "min_range_m": np.repeat(lo.astype(np.float64), k),
        "max_range_m": np.repeat(hi.astype(np.float64), k),
    }


def _const(v: float | None) -> float:
    return math.nan if v is None else float(v)
