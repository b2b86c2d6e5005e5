"""Batch decoding: one numpy structured dtype over many messages of one connection at once.

A message type whose serialized layout is the same for every message of a
batch (equal lengths, the same string bytes and sequence counts) is decoded
by reading its fields as strided columns of the concatenated payloads, not
message by message. The layout is worked out from one message by a walk
that follows rosbags' generated deserializers rule for rule (ROS 1: packed
little-endian; CDR: the 4-byte encapsulation header, alignment relative to
the end of it, the static alignment tracking rosbags' code generator does,
both endiannesses), so a batch decodes to exactly what rosbags' deserializer
gives for each message. Messages whose layout differs from the first are
decoded against their own first message (a group per layout); what still
does not fit is left to the per-message path (``Grouped.rest``), counted in
``COUNTERS``.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from typing import Any

import numpy as np
from rosbags.interfaces import Nodetype
from rosbags.serde.utils import SIZEMAP, align, align_after
from rosbags.typesys.store import Typestore

#: Debug counters the tests read: batches and messages decoded by layout, and those left to rosbags.
COUNTERS: Counter[str] = Counter()
#: A batch split into more layouts than this is not worth the walks: the rest goes message by message.
MAX_GROUPS = 16

_NP = {
    "bool": "u1",
    "byte": "i1",
    "char": "u1",
    "int8": "i1",
    "uint8": "u1",
    "int16": "i2",
    "uint16": "u2",
    "int32": "i4",
    "uint32": "u4",
    "int64": "i8",
    "uint64": "u8",
    "float32": "f4",
    "float64": "f8",
}
_U32 = np.dtype("<u4")
_SIZE: dict[str, int] = {k: np.dtype(v).itemsize for k, v in _NP.items()}

Path = tuple[str | int, ...]


class Unfit(Exception):
    """Internal: this message cannot be decoded by layout (rosbags would refuse it, or the type is unsupported)."""


@dataclass
class Layout:
    """Where one message's fields lie: numeric leaves by offset, strings as constants, bytes that must match."""

    #: (path, byte offset in the payload, base type, element count or -1 for a scalar)
    leaves: list[tuple[Path, int, str, int]] = field(default_factory=list)
    #: (path, value) of string fields (and lists of strings), constant across the batch
    consts: list[tuple[Path, Any]] = field(default_factory=list)
    #: byte ranges (start, end) that fix the layout: string bytes, sequence counts, CDR header
    fixed: list[tuple[int, int]] = field(default_factory=list)
    size: int = 0


class _Walk:
    """One message walked by its type's field definitions, as rosbags' deserializer would read it."""

    def __init__(self, store: Typestore, data: bytes | memoryview, cdr: bool, little: bool, base: int) -> None:
        self.store = store
        self.buf = memoryview(data)[base:]
        self.cdr = cdr
        self.u32 = _U32 if little else _U32.newbyteorder(">")
        self.base = base
        self.out = Layout()

    def count(self, pos: int) -> int:
        if pos + 4 > len(self.buf):
            raise Unfit("count past the end")
        self.out.fixed.append((self.base + pos, self.base + pos + 4))
        return int(np.frombuffer(self.buf, self.u32, 1, pos)[0])

    def string(self, pos: int, path: Path) -> tuple[str, int]:
        n = self.count(pos)
        end = pos + 4 + n
        if n < int(self.cdr) or end > len(self.buf) or (self.cdr and self.buf[end - 1] != 0):
            raise Unfit("bad string")
        self.out.fixed.append((self.base + pos + 4, self.base + end))
        return bytes(self.buf[pos + 4 : end - int(self.cdr)]).decode(), end

    def leaf(self, path: Path, pos: int, typ: str, n: int) -> int:
        if typ not in _NP:
            raise Unfit(f"type {typ}")
        end = pos + _SIZE[typ] * (n if n >= 0 else 1)
        if end > len(self.buf):
            raise Unfit("field past the end")
        self.out.leaves.append((path, self.base + pos, typ, n))
        return end

    def strings(self, pos: int, path: Path, n: int, aligned_first: bool) -> int:
        vals = []
        for k in range(n):
            if self.cdr and (k or aligned_first):
                pos = (pos + 3) & -4
            v, pos = self.string(pos, (*path, k))
            vals.append(v)
        self.out.consts.append((path, vals))
        return pos

    def walk(self, msgtype: str, pos: int, path: Path) -> int:
        """The end of the message of ``msgtype`` at ``pos``; its fields recorded under ``path``."""
        fields = self.store.get_msgdef(msgtype).fields
        aligned = 8
        for fcurr, fnext in pairwise([*fields, None]):
            assert fcurr is not None
            name, desc = fcurr
            if not self.cdr and name == "structure_needs_at_least_one_member":
                continue
            pos, aligned = self._field(desc, pos, (*path, name), aligned)
            if self.cdr and fnext is not None and aligned < (a := align(fnext[1], self.store)):
                pos, aligned = (pos + a - 1) & -a, a
        return pos

    def _field(self, desc: Any, pos: int, path: Path, aligned: int) -> tuple[int, int]:
        kind, sub = desc
        if kind == Nodetype.NAME:
            return self.walk(sub, pos, path), align_after(desc, self.store)
        if kind == Nodetype.BASE:
            if sub[0] == "string":
                v, pos = self.string(pos, path)
                self.out.consts.append((path, v))
                return pos, 1
            return self.leaf(path, pos, sub[0], -1), SIZEMAP.get(sub[0], 1)
        if kind == Nodetype.ARRAY:
            return self._items(sub[0], sub[1], pos, path, aligned, fixed=True)
        n = self.count(pos)
        pos, _ = self._items(sub[0], n, pos + 4, path, 4, fixed=False)
        return pos, min(4, self._after_items(sub[0], n))

    def _after_items(self, sub: Any, n: int) -> int:
        if sub[0] == Nodetype.BASE:
            return 1 if sub[1][0] == "string" else align(sub, self.store)
        return align_after(sub, self.store)

    def _items(self, sub: Any, n: int, pos: int, path: Path, aligned: int, fixed: bool) -> tuple[int, int]:
        if not fixed:
            if sub[0] != Nodetype.BASE:
                minimum = int(self.cdr)
            elif sub[1][0] == "string":
                minimum = 5 if self.cdr else 4
            else:
                minimum = SIZEMAP.get(sub[1][0], 1)
            if pos + n * minimum > len(self.buf) or n > self.store.max_sequence_length:
                raise Unfit("sequence too long")
        if sub[0] == Nodetype.BASE:
            typ = sub[1][0]
            if typ == "string":
                return self.strings(pos, path, n, aligned_first=not fixed), 1
            a = SIZEMAP.get(typ, 1)
            if self.cdr and not fixed and n and aligned < a:
                pos = (pos + a - 1) & -a
            return self.leaf(path, pos, typ, n), a
        before, after = align(sub, self.store), align_after(sub, self.store)
        for k in range(n):
            if self.cdr and (not fixed or before > after):
                pos = (pos + before - 1) & -before
            pos = self.walk(sub[1], pos, (*path, k))
        return pos, after


def layout_of(store: Typestore, msgtype: str, data: bytes | memoryview, flavour: str) -> Layout:
    """The layout of one serialized message (``flavour`` "ros1" or "cdr"); Unfit when rosbags would refuse it."""
    if flavour == "ros1":
        w = _Walk(store, data, cdr=False, little=True, base=0)
        end = w.walk(msgtype, 0, ())
        if end != len(data):
            raise Unfit("size mismatch")
    else:
        if len(data) < 4 or data[0] != 0 or data[1] > 1:
            raise Unfit("CDR header")
        w = _Walk(store, data, cdr=True, little=bool(data[1]), base=4)
        w.out.fixed.append((0, 4))
        end = w.walk(msgtype, 0, ())
        if end + 4 + 3 < len(data) or end + 4 > len(data):
            raise Unfit("size mismatch")
    w.out.size = len(data)
    return w.out


def _columns(layout: Layout, rows: np.ndarray, little: bool) -> dict[Path, Any]:
    """Every field of the messages ``rows`` ((n, size) uint8) as arrays (strings: their constant value)."""
    order = "<" if little else ">"
    names, formats, offsets = [], [], []
    for k, (_path, off, typ, n) in enumerate(layout.leaves):
        names.append(f"f{k}")
        base = order + _NP[typ]
        formats.append((base, (n,)) if n >= 0 else base)
        offsets.append(off)
    dt = np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": layout.size})
    rec = rows.reshape(-1).view(dt) if names else None
    out: dict[Path, Any] = {}
    for k, (path, _off, typ, n) in enumerate(layout.leaves):
        assert rec is not None
        col = rec[f"f{k}"]
        if typ == "bool":
            col = col != 0 if n < 0 else col.view(np.bool_)
        # a copy: a view would keep every payload byte of the batch alive until the tables are built
        out[path] = col.astype(col.dtype.newbyteorder("="))
    for path, value in layout.consts:
        out[path] = value
    return out


@dataclass
class Grouped:
    """A batch decoded by layout: one column dict per group with the batch positions it covers; the rest."""

    groups: list[tuple[np.ndarray, dict[Path, Any]]]
    #: positions in the batch left to the per-message path (their layout did not fit)
    rest: np.ndarray


class Listed:
    """Payloads as a list of bytes (the per-message readers' batches)."""

    def __init__(self, payloads: Sequence[bytes]) -> None:
        self.payloads = payloads
        self.lengths = np.fromiter(map(len, payloads), dtype=np.int64, count=len(payloads))

    def joined(self, pos: np.ndarray) -> bytes:
        """The payloads at ``pos`` (ascending), concatenated."""
        if len(pos) == len(self.payloads):
            return b"".join(self.payloads)
        return b"".join(map(self.payloads.__getitem__, pos.tolist()))

    def one(self, k: int) -> bytes:
        """Payload ``k``."""
        return self.payloads[k]


class Joined:
    """Payloads already concatenated, with their lengths (what the sqlite3 intake gathers)."""

    def __init__(self, blob: bytes, lengths: np.ndarray) -> None:
        self.blob, self.lengths = blob, lengths
        self.ends = np.cumsum(lengths)

    def joined(self, pos: np.ndarray) -> bytes:
        """The payloads at ``pos`` (ascending), concatenated."""
        if len(pos) == len(self.lengths):
            return self.blob
        view, ends, lengths = memoryview(self.blob), self.ends[pos].tolist(), self.lengths[pos].tolist()
        return b"".join([view[e - n : e] for e, n in zip(ends, lengths)])

    def one(self, k: int) -> bytes:
        """Payload ``k``."""
        end = int(self.ends[k])
        return self.blob[end - int(self.lengths[k]) : end]


def decode_batch(store: Typestore, msgtype: str, payloads: Sequence[bytes], flavour: str) -> Grouped:
    """Decode the messages ``payloads`` of one connection by layout, group by group (see the module docstring)."""
    return decode(store, msgtype, Listed(payloads), flavour)


def decode(store: Typestore, msgtype: str, payloads: Listed | Joined, flavour: str) -> Grouped:
    """``decode_batch`` of payloads held as a list or already concatenated (positions count in them)."""
    lengths = payloads.lengths
    n = len(lengths)
    groups: list[tuple[np.ndarray, dict[Path, Any]]] = []
    rest: list[np.ndarray] = []
    sizes = np.unique(lengths)
    for size in sizes.tolist():
        pos = np.arange(n) if len(sizes) == 1 else np.flatnonzero(lengths == size)
        rows = np.frombuffer(payloads.joined(pos), dtype=np.uint8).reshape(len(pos), size)
        left = np.arange(len(pos))
        while len(left) and len(groups) < MAX_GROUPS:
            first = rows[left[0]].tobytes()
            try:
                layout = layout_of(store, msgtype, first, flavour)
            except Exception:  # noqa: BLE001 - a damaged message may make the walk fail anywhere: rosbags decides
                rest.append(pos[left[:1]])
                left = left[1:]
                continue
            same = _same_fixed(rows, left, layout.fixed)
            mine = left[same]
            little = flavour == "ros1" or bool(first[1])
            group_rows = rows if len(mine) == len(rows) else rows[mine]
            groups.append((pos[mine], _columns(layout, group_rows, little)))
            left = left[~same]
        rest.append(pos[left])
    left_over = np.sort(np.concatenate(rest)) if rest else np.arange(0)
    COUNTERS["batches"] += 1
    COUNTERS["layout_groups"] += len(groups)
    COUNTERS["vector_messages"] += n - len(left_over)
    if len(left_over):
        COUNTERS["fallback_batches"] += 1
        COUNTERS["fallback_messages"] += len(left_over)
    return Grouped(groups, left_over)


def _same_fixed(rows: np.ndarray, left: np.ndarray, fixed: list[tuple[int, int]]) -> np.ndarray:
    """Which of the messages ``rows[left]`` hold the same layout bytes (``fixed`` ranges) as ``rows[left[0]]``.

    Each run of adjacent ranges is one opaque (``V``) field of a structured view
    of the rows, compared as bytes: one pass per run, whatever its alignment.
    """
    sub = rows if len(left) == len(rows) else rows[left]
    runs: list[list[int]] = []
    for a, b in sorted(fixed):
        if runs and a <= runs[-1][1]:
            runs[-1][1] = max(runs[-1][1], b)
        elif b > a:
            runs.append([a, b])
    same = np.ones(len(left), dtype=bool)
    if not runs or not len(left):
        return same
    dt = np.dtype(
        {
            "names": [f"r{k}" for k in range(len(runs))],
            "formats": [f"V{b - a}" for a, b in runs],
            "offsets": [a for a, _ in runs],
            "itemsize": sub.shape[1],
        }
    )
    rec = np.ascontiguousarray(sub).reshape(-1).view(dt)
    for k in range(len(runs)):
        col = rec[f"r{k}"]
        same &= col == col[0]
    return same
