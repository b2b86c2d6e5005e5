"""From decoded messages to table rows: field access, converters, per-signal handlers, the tables.

A handler takes ``(message, log_time_ns, file_index)`` and appends one row
tuple (or one per probe) to its ``Table``; ``finish`` turns a table's rows
into its DataFrame once, at the end. The handlers are the per-message hot
path: each is a closure built once per topic, doing the least Python work a
row needs (one attribute fetch, one tuple, one append).
"""

from __future__ import annotations

import math
import operator
import re
import weakref
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pandas as pd

from uuvlab.onboard import wrap360
from uuvlab.onboard.messages import payload_fields

from .. import columns
from ..model import column_dtype, empty_table
from ..topicmap import SignalSource

# Decoded messages are rosbags' generated classes, one per message type and
# made at run time: nothing static to type them with.
Msg = Any
#: (message, log_time_ns, file index) -> None; appends the message's row(s) to its table.
Handler = Callable[[Msg, int, int], None]
Row = tuple[Any, ...]
_Append = Callable[[Row], None]

_INDEX = re.compile(r"^(.*)\[(\d+)\]$")


def field_getter(path: str) -> Callable[[Msg], Any]:
    """A getter for a dotted field path with an optional trailing ``[i]`` index."""
    m = _INDEX.match(path)
    if m:
        inner, idx = field_getter(m.group(1)), int(m.group(2))
        return lambda msg: inner(msg)[idx]
    return operator.attrgetter(path)


def _quat_yaw(q: Msg) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


#: The topic map's value converters (``topicmap.CONVERTERS``): field value -> compass degrees.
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


def _header_ns(msg: Msg) -> int:
    s = msg.header.stamp
    ns: int = s.sec * 1_000_000_000 + s.nanosec
    return ns


#: The order of the values in one row tuple, per table (after stamp_ns, log_time_ns, file index):
#: the topic-mapped signals' own layout, and the uuv_msgs tables' payload fields as the message has them.
LAYOUT: dict[str, tuple[str, ...]] = {
    "ranges": ("probe", "range_m", "min_range_m", "max_range_m"),
    "heading": ("heading_deg",),
    "target": ("heading_deg",),
    **{name: payload_fields(cls) for name, cls in columns.MESSAGE_TABLES.items()},
}


class Table:
    """The rows of one MissionLog table being filled, columns built at the end.

    ``rows``: one tuple per row from the per-message path; ``chunks``: column
    dicts from the batch path (``intake``), keyed as ``LAYOUT`` with
    ``stamp_ns``, ``log_time_ns`` and ``_idx`` first.
    """

    def __init__(self, name: str) -> None:
        self.name = name
        self.rows: list[Row] = []
        self.chunks: list[dict[str, Any]] = []


#: handler -> (its source, its table): what the batch path needs to produce the same rows as columns
_SPECS: weakref.WeakKeyDictionary[Handler, tuple[SignalSource, Table]] = weakref.WeakKeyDictionary()


def spec_of(handler: Handler) -> tuple[SignalSource, Table] | None:
    """The source and table of a handler ``make_handler`` made (None for any other function)."""
    return _SPECS.get(handler)


def make_handler(src: SignalSource, table: Table) -> Handler:
    """A function (msg, log_time_ns, file_index) -> None appending one message's row(s).

    One tuple per row keeps the per-message cost at one append; fixed-size
    arrays (ranges_m[4], thrust_n[4]) are kept whole and split at the end.
    """
    add = table.rows.append
    if src.signal == "ranges":
        h = _ranges_handler(src, add)
    elif src.signal in ("heading", "target"):
        h = _value_handler(src, add)
    elif src.signal in columns.MESSAGE_TABLES:
        h = _message_handler(
            payload_fields(columns.MESSAGE_TABLES[src.signal]), add, columns.ADDED_LATER.get(src.signal, {})
        )
    else:
        raise AssertionError(src.signal)
    _SPECS[h] = (src, table)
    return h


def _ranges_handler(src: SignalSource, add: _Append) -> Handler:
    """Ranges of one probe per message (sensor_msgs/Range and the like), or of every probe in one array."""
    get = field_getter(src.field or "range")
    gmin = field_getter(src.min_field) if src.min_field else None
    gmax = field_getter(src.max_field) if src.max_field else None
    cmin = math.nan if src.min_range_m is None else float(src.min_range_m)
    cmax = math.nan if src.max_range_m is None else float(src.max_range_m)
    use_log_time = src.stamp == "log_time"
    if not src.probe:
        return _all_probes_handler(src.probes, get, gmin, gmax, cmin, cmax, use_log_time, add)
    p = src.probe
    if gmin and gmax and not use_log_time:
        # the contract's case (every field in the message, header stamp): no per-row branches

        def h_fast(msg: Msg, t: int, i: int) -> None:
            s = msg.header.stamp
            add((s.sec * 1_000_000_000 + s.nanosec, t, i, p, float(get(msg)), float(gmin(msg)), float(gmax(msg))))

        return h_fast

    def h(msg: Msg, t: int, i: int) -> None:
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


def _all_probes_handler(
    probes: tuple[str, ...],
    get: Callable[[Msg], Any],
    gmin: Callable[[Msg], Any] | None,
    gmax: Callable[[Msg], Any] | None,
    cmin: float,
    cmax: float,
    use_log_time: bool,
    add: _Append,
) -> Handler:
    """One row per probe from a message whose array field holds every probe's range."""

    def h_all(msg: Msg, t: int, i: int) -> None:
        arr = get(msg)
        lo = float(gmin(msg)) if gmin else cmin
        hi = float(gmax(msg)) if gmax else cmax
        st = t if use_log_time else _header_ns(msg)
        vals = [float(arr[k]) for k in range(len(probes))]
        for p, v in zip(probes, vals):
            add((st, t, i, p, v, lo, hi))

    return h_all


def _value_handler(src: SignalSource, add: _Append) -> Handler:
    """A heading-like value: one field, converted to compass degrees."""
    get = field_getter(src.field or "heading_deg")
    conv = CONVERT[src.convert]
    use_log_time = src.stamp == "log_time"

    def hv(msg: Msg, t: int, i: int) -> None:
        add((t if use_log_time else _header_ns(msg), t, i, conv(get(msg))))

    return hv


def _message_handler(fields: tuple[str, ...], add: _Append, added_later: dict[str, Any]) -> Handler:
    """A uuv_msgs message: its payload fields as they are (arrays split in ``finish``).

    A message recorded before a field was added (``columns.ADDED_LATER``) lacks it: the field
    reads as its default there, any other missing field is an error as before.
    """
    get = operator.attrgetter(*fields)  # several names: always a tuple

    def old(msg: Msg) -> tuple[Any, ...]:
        return tuple(getattr(msg, f, added_later[f]) if f in added_later else getattr(msg, f) for f in fields)

    def hf(msg: Msg, t: int, i: int) -> None:
        s = msg.header.stamp
        try:
            values = get(msg)
        except AttributeError:
            if not added_later:
                raise
            values = old(msg)
        add((s.sec * 1_000_000_000 + s.nanosec, t, i) + values)

    return hf


def _stack(arrays: Sequence[Any], width: int, dtype: type[np.generic]) -> np.ndarray:
    """n fixed-size arrays (numpy arrays or lists, or one (n, width) array) as an (n, width) array."""
    if isinstance(arrays, np.ndarray):
        return arrays.astype(dtype, copy=False).reshape(-1, width)
    if arrays and isinstance(arrays[0], np.ndarray):
        return np.concatenate(arrays).astype(dtype, copy=False).reshape(-1, width)
    return np.asarray(arrays, dtype=dtype).reshape(-1, width)


def _split_arrays(c: dict[str, Any]) -> None:
    """Replace each fixed-size array field in ``c`` by one column per element (``columns.SPLIT``)."""
    for name, cols in columns.SPLIT.items():
        if name in c:
            dtype = np.int64 if column_dtype(cols[0]) == "int64" else np.float64
            arr = _stack(c.pop(name), len(cols), dtype)
            for k, col in enumerate(cols):
                c[col] = arr[:, k]


def _column(col: str, values: Any, n: int) -> np.ndarray | pd.Series:
    """One table column of ``n`` values in the column's dtype."""
    dt = column_dtype(col)
    if dt == "str":
        return pd.Series(values, dtype="str")
    if isinstance(values, np.ndarray):
        return values.astype(dt, copy=False)
    return np.fromiter(values, dtype=dt, count=n)


def _row_fields(table: Table) -> list[dict[str, Any]]:
    """The table's rows and chunks as field dicts (fixed-size arrays split), in the order they came."""
    parts: list[dict[str, Any]] = []
    names = ("stamp_ns", "log_time_ns", "_idx") + LAYOUT[table.name]
    if table.rows:
        # each field's values: a tuple from zip(*rows)
        parts.append(dict(zip(names, zip(*table.rows))))
    table.rows = []
    parts += table.chunks
    table.chunks = []
    for c in parts:
        _split_arrays(c)
    return parts


def _merged(col: str, parts: list[dict[str, Any]]) -> np.ndarray | pd.Series:
    """One column of every part, in the column's dtype."""
    if len(parts) == 1:
        values = parts[0][col]
        return _column(col, values, len(values))
    if column_dtype(col) == "str":
        return pd.Series([v for c in parts for v in c[col]], dtype="str")
    return np.concatenate([np.asarray(_column(col, c[col], len(c[col]))) for c in parts])


def finish(table: Table, rank: np.ndarray, start_ns: int) -> pd.DataFrame:
    """Build the table's DataFrame once, sorted by seq (``rank``: seq by file index)."""
    parts = _row_fields(table)
    if not parts:
        return empty_table(table.name)
    seq = rank[_index(parts)]
    n = len(seq)
    stamp = np.asarray(_merged("stamp_ns", parts), dtype=np.int64)
    data: dict[str, np.ndarray | pd.Series] = {}
    for col in columns.TABLES[table.name]:
        if col == "t_s":
            data[col] = (stamp - start_ns) / 1e9
        elif col == "seq":
            data[col] = seq
        elif col == "stamp_ns":
            data[col] = stamp
        else:
            data[col] = _merged(col, parts)
    df = pd.DataFrame(data)
    order = np.argsort(seq, kind="stable")
    if not np.array_equal(order, np.arange(n)):
        df = df.iloc[order].reset_index(drop=True)
    return df


def _index(parts: list[dict[str, Any]]) -> np.ndarray:
    """Every part's file indices, in order (the batch path's are arrays already: no element-wise copy)."""
    return np.concatenate([_int64(c["_idx"]) for c in parts])


def _int64(values: Any) -> np.ndarray:
    if isinstance(values, np.ndarray):
        return values.astype(np.int64, copy=False)
    return np.fromiter(values, dtype=np.int64, count=len(values))
