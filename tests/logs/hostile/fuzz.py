"""Fuzz ``open_log`` with Hypothesis-driven byte and structure mutations of small seed logs.

The rule checked for every mutated input: ``open_log(path, cache=False)`` returns a
``MissionLog`` or raises a ``LogError``; nothing else (``KeyError``, ``MemoryError``,
``RecursionError``...), no example longer than ``EXAMPLE_TIMEOUT_S`` and no allocation
past ``RLIMIT_AS`` (2 GiB).

Layout, so that a bomb or a hang cannot take the caller down:

* ``write_seeds`` writes one small log per format with uuvlab's own writers from a
  short simulation (tens of KB each).
* ``run_target`` (the parent: the pytest test or ``main``) runs one child per target,
  ``python -m tests.logs.hostile.fuzz --child ...``, under a wall-clock timeout, and
  reads back what the child recorded. A child that dies (segfault, abort, the hard
  watchdog) is restarted after the example it died on, and that example is a finding.
* The child sets ``RLIMIT_AS``, loads the suite's Hypothesis profile
  (``tests/conftest.py``: derandomised when ``CI=true``) and runs one ``@given`` test
  until its time budget is spent. Each example draws 1-4 mutations (bit flips, set
  bytes, truncation, inserted/deleted runs, splices from other seeds, and
  structure-aware ones: an integer or string field of a ROS 1 record header or an
  MCAP record, with or without fixing the enclosing lengths and checksums, an edit
  inside a decompressed chunk that is compressed again, SQL updates that give a
  sqlite column a value of another type, YAML values swapped for hostile ones). A
  failure is not raised to Hypothesis (no shrinking, so the budget holds and the run
  goes on to find other failures): it is saved, input and all, under the output
  folder, one folder per distinct (exception class, innermost uuvlab frame).

Run longer locally: ``UUVLAB_FUZZ_SECONDS=600 .venv/bin/python -m tests.logs.hostile.fuzz
--out /tmp/fuzz-findings`` (or the same variable with pytest).
"""

from __future__ import annotations

import argparse
import bz2
import faulthandler
import hashlib
import json
import os
import resource
import shutil
import signal
import sqlite3
import struct
import subprocess
import sys
import tempfile
import time
import traceback
import zlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType, TracebackType
from typing import Any, Literal

REPO = Path(__file__).resolve().parents[3]
TWO_GIB = 2 << 30
#: A single example that runs longer than this is a hang (a Python-level alarm; a
#: watchdog thread kills the child ``HARD_GRACE_S`` later if the alarm cannot fire).
EXAMPLE_TIMEOUT_S = 20
HARD_GRACE_S = 10
#: Examples per target in the test suite: a count, not a time budget, so that what CI covers does
#: not depend on how fast or busy its machine is (with ``CI=true`` the examples are derandomised
#: too: the same inputs on every run). ``UUVLAB_FUZZ_SECONDS`` switches to a time budget for a
#: longer, random local exploration.
SUITE_EXAMPLES = 40
#: The suite's run is bounded by its example count; this only stops a target that hangs outright.
SUITE_SAFETY_SECONDS = 900.0
#: Child restarts per target after a crash before the target is given up.
MAX_RESTARTS = 8
SIM_SECONDS = 2.0

ROS1_MAGIC = b"#ROSBAG V2.0\n"
MCAP_MAGIC = b"\x89MCAP0\r\n"


@dataclass(frozen=True)
class Target:
    """One fuzzed input: the seed log (``seed``, relative to the seed folder) and the file mutated in it."""

    name: str
    seed: str  # what open_log is given: a file or a bag folder
    member: str  # the mutated file, relative to the seed folder
    kind: str  # ros1 | mcap | sqlite | yaml: which structure-aware mutations apply


TARGETS: dict[str, Target] = {
    t.name: t
    for t in (
        Target("ros1", "plain.bag", "plain.bag", "ros1"),
        Target("ros1-bz2", "bz2.bag", "bz2.bag", "ros1"),
        Target("ros1-lz4", "lz4.bag", "lz4.bag", "ros1"),
        Target("ros2-mcap", "r2mcap", "r2mcap/r2mcap.mcap", "mcap"),
        Target("ros2-sqlite3-db3", "r2sqlite", "r2sqlite/r2sqlite.db3", "sqlite"),
        Target("ros2-sqlite3-metadata", "r2sqlite", "r2sqlite/metadata.yaml", "yaml"),
        Target("mcap", "plain.mcap", "plain.mcap", "mcap"),
        Target("mcap-zstd", "zstd.mcap", "zstd.mcap", "mcap"),
        Target("mcap-ros1", "ros1.mcap", "ros1.mcap", "mcap"),
    )
}

#: seed name -> (format, compression) for ``write_log``
_SEEDS: dict[str, tuple[str, str | None]] = {
    "plain.bag": ("ros1", None),
    "bz2.bag": ("ros1", "bz2"),
    "lz4.bag": ("ros1", "lz4"),
    "r2mcap": ("ros2-mcap", None),
    "r2sqlite": ("ros2-sqlite3", None),
    "plain.mcap": ("mcap", None),
    "zstd.mcap": ("mcap", "zstd"),
    "ros1.mcap": ("mcap-ros1", None),
}


def write_seeds(root: Path, duration_s: float = SIM_SECONDS) -> Path:
    """Write one small log per seed into ``root`` (created) from a short simulation; return ``root``."""
    from uuvlab.logs.writers import write_log
    from uuvlab.sim.runner import simulate
    from uuvlab.sim.scenarios import get_scenario

    root.mkdir(parents=True, exist_ok=True)
    run = simulate(get_scenario("pool-case-1"), seed=1, duration_s=duration_s)
    for name, (fmt, compression) in _SEEDS.items():
        if not (root / name).exists():
            write_log(run.records, root / name, fmt, compression=compression)
    return root


# --------------------------------------------------------------------------- parsing
@dataclass(frozen=True)
class Field:
    """A field found by parsing: where it is, how wide, what it holds and the lengths that enclose it.

    ``kind``: ``int`` (little-endian, ``size`` bytes), ``off`` (an absolute file offset,
    u64), ``str`` (bytes whose length is stored in ``enclosing[0]``), ``serial``
    (a one-byte sqlite record serial type). ``enclosing`` are (offset, width) of the
    length fields that count this field's bytes, innermost first: a structure-aware
    edit that changes the field's length adds the difference to each.
    """

    offset: int
    size: int
    kind: str
    name: str
    enclosing: tuple[tuple[int, int], ...] = ()


@dataclass(frozen=True)
class Chunk:
    """A compressed (or stored) chunk: its payload and what must change when the payload does.

    ``lengths``: (offset, width) of fields holding the payload's stored length;
    ``size``: (offset, width) of the field holding its uncompressed length;
    ``crc``: offset of the u32 CRC of the uncompressed payload (MCAP), or None.
    """

    offset: int  # of the record that holds it (offset fields past it shift with it)
    start: int
    end: int
    codec: str
    lengths: tuple[tuple[int, int], ...]
    size: tuple[int, int] | None
    crc: int | None
    inner: str  # the parser of the uncompressed payload: ros1 | mcap


@dataclass
class Parsed:
    """The fields and chunks of one input, best effort (parsing stops at the first inconsistency)."""

    fields: list[Field] = field(default_factory=list)
    chunks: list[Chunk] = field(default_factory=list)

    def extend(self, other: Parsed) -> None:
        """Add another parse's fields and chunks."""
        self.fields.extend(other.fields)
        self.chunks.extend(other.chunks)


def _u(data: bytes | bytearray, off: int, size: int) -> int:
    return int.from_bytes(data[off : off + size], "little")


_ROS1_INT = {"op": 1, "conn": 4, "count": 4, "ver": 4, "conn_count": 4, "chunk_count": 4, "size": 4}
_ROS1_U64 = {"time", "start_time", "end_time"}
_ROS1_OFF = {"index_pos", "chunk_pos"}


def _ros1_header(data: bytes, start: int, end: int, enc: tuple[tuple[int, int], ...], out: Parsed) -> dict[str, int]:
    """Parse ``name=value`` fields in [start, end); return name -> offset of the value."""
    where: dict[str, int] = {}
    p = start
    while p + 4 <= end:
        flen = _u(data, p, 4)
        if p + 4 + flen > end:
            break
        out.fields.append(Field(p, 4, "int", "field_len", enc))
        body = data[p + 4 : p + 4 + flen]
        name, eq, value = body.partition(b"=")
        if eq:
            key = name.decode("latin-1")
            voff = p + 4 + len(name) + 1
            where[key] = voff
            vlen = len(value)
            if key in _ROS1_INT and vlen == _ROS1_INT[key]:
                out.fields.append(Field(voff, vlen, "int", key))
            elif key in _ROS1_U64 and vlen == 8:
                out.fields.append(Field(voff, 4, "int", key + ".sec"))
                out.fields.append(Field(voff + 4, 4, "int", key + ".nsec"))
            elif key in _ROS1_OFF and vlen == 8:
                out.fields.append(Field(voff, 8, "off", key))
            else:
                out.fields.append(Field(voff, vlen, "str", key, ((p, 4), *enc)))
        p += 4 + flen
    return where


def parse_ros1(data: bytes, start: int = 0, end: int | None = None, enc: tuple[tuple[int, int], ...] = ()) -> Parsed:
    """Records of a ROS 1 bag (or of an uncompressed chunk's payload) in [start, end)."""
    end = len(data) if end is None else end
    out = Parsed()
    pos = start + len(ROS1_MAGIC) if data[start : start + len(ROS1_MAGIC)] == ROS1_MAGIC else start
    while pos + 4 <= end:
        hlen = _u(data, pos, 4)
        hend = pos + 4 + hlen
        if hend + 4 > end:
            break
        out.fields.append(Field(pos, 4, "int", "header_len", enc))
        where = _ros1_header(data, pos + 4, hend, ((pos, 4), *enc), out)
        dlen = _u(data, hend, 4)
        dstart, dend = hend + 4, hend + 4 + dlen
        if dend > end:
            break
        out.fields.append(Field(hend, 4, "int", "data_len", enc))
        op = data[where["op"]] if "op" in where else -1
        denc = ((hend, 4), *enc)
        if op == 0x05 and "compression" in where:
            c0 = where["compression"]
            codec = data[c0 : c0 + _u(data, c0 - len("compression=") - 4, 4) - len("compression=")].decode("latin-1")
            size = (where["size"], 4) if "size" in where else None
            out.chunks.append(Chunk(pos, dstart, dend, codec, ((hend, 4),), size, None, "ros1"))
            if codec == "none":
                out.extend(parse_ros1(data, dstart, dend, denc + ((size,) if size else ())))
        elif op == 0x07:
            _ros1_header(data, dstart, dend, denc, out)
        elif op == 0x04:
            for q in range(dstart, dend - 11, 12):
                out.fields += [Field(q, 4, "int", "index.sec"), Field(q + 8, 4, "int", "index.offset")]
        elif op == 0x06:
            for q in range(dstart, dend - 7, 8):
                out.fields += [Field(q, 4, "int", "chunkinfo.conn"), Field(q + 4, 4, "int", "chunkinfo.count")]
        elif op == 0x02 and dlen:
            out.fields.append(Field(dstart, dlen, "str", "message.data", denc))
        pos = dend
    return out


# MCAP record layouts by opcode: (name, kind) with kinds u8/u16/u32/u64/off (u64 file offset),
# str (u32 length + bytes), b32 (u32 length + bytes), b64 (u64 length + bytes),
# m-off (map u16 -> file offset), m-int (map u16 -> u64), m-str (map str -> str), rest, records.
_MCAP: dict[int, tuple[tuple[str, str], ...]] = {
    0x01: (("profile", "str"), ("library", "str")),
    0x02: (("summary_start", "off"), ("summary_offset_start", "off"), ("summary_crc", "u32")),
    0x03: (("id", "u16"), ("name", "str"), ("encoding", "str"), ("data", "b32")),
    0x04: (("id", "u16"), ("schema_id", "u16"), ("topic", "str"), ("message_encoding", "str"), ("metadata", "m-str")),
    0x05: (("channel_id", "u16"), ("sequence", "u32"), ("log_time", "u64"), ("publish_time", "u64"), ("data", "rest")),
    0x06: (
        ("message_start_time", "u64"),
        ("message_end_time", "u64"),
        ("uncompressed_size", "u64"),
        ("uncompressed_crc", "u32"),
        ("compression", "str"),
        ("records", "records"),
    ),
    0x07: (("channel_id", "u16"), ("records", "b32")),
    0x08: (
        ("message_start_time", "u64"),
        ("message_end_time", "u64"),
        ("chunk_start_offset", "off"),
        ("chunk_length", "u64"),
        ("message_index_offsets", "m-off"),
        ("message_index_length", "u64"),
        ("compression", "str"),
        ("compressed_size", "u64"),
        ("uncompressed_size", "u64"),
    ),
    0x09: (("log_time", "u64"), ("create_time", "u64"), ("name", "str"), ("media_type", "str"), ("data", "b64")),
    0x0A: (
        ("offset", "off"),
        ("length", "u64"),
        ("log_time", "u64"),
        ("create_time", "u64"),
        ("data_size", "u64"),
        ("name", "str"),
        ("media_type", "str"),
    ),
    0x0B: (
        ("message_count", "u64"),
        ("schema_count", "u16"),
        ("channel_count", "u32"),
        ("attachment_count", "u32"),
        ("metadata_count", "u32"),
        ("chunk_count", "u32"),
        ("message_start_time", "u64"),
        ("message_end_time", "u64"),
        ("channel_message_counts", "m-int"),
    ),
    0x0C: (("name", "str"), ("metadata", "m-str")),
    0x0D: (("offset", "off"), ("length", "u64"), ("name", "str")),
    0x0E: (("group_opcode", "u8"), ("group_start", "off"), ("group_length", "u64")),
    0x0F: (("data_section_crc", "u32"),),
}
_WIDTH = {"u8": 1, "u16": 2, "u32": 4, "u64": 8, "off": 8}


def _mcap_str(data: bytes, p: int, end: int, name: str, enc: tuple[tuple[int, int], ...], out: Parsed) -> int:
    """A u32-length-prefixed string or byte run at ``p``; return the offset after it (or -1)."""
    if p + 4 > end:
        return -1
    n = _u(data, p, 4)
    if p + 4 + n > end:
        return -1
    out.fields.append(Field(p, 4, "int", name + ".len", enc))
    out.fields.append(Field(p + 4, n, "str", name, ((p, 4), *enc)))
    return p + 4 + n


def _mcap_record(
    data: bytes, op: int, p: int, end: int, rec: int, enc: tuple[tuple[int, int], ...], out: Parsed
) -> None:
    """The fields of one record's content [p, end); ``rec`` is the record's offset."""
    where: dict[str, int] = {}
    for name, kind in _MCAP.get(op, ()):
        where[name] = p
        if kind in _WIDTH:
            w = _WIDTH[kind]
            if p + w > end:
                return
            out.fields.append(Field(p, w, "off" if kind == "off" else "int", name))
            p += w
        elif kind in ("str", "b32"):
            p = _mcap_str(data, p, end, name, enc, out)
        elif kind == "b64":
            if p + 8 > end or p + 8 + _u(data, p, 8) > end:
                return
            n = _u(data, p, 8)
            out.fields += [Field(p, 8, "int", name + ".len", enc), Field(p + 8, n, "str", name, ((p, 8), *enc))]
            p += 8 + n
        elif kind.startswith("m-"):
            if p + 4 > end or p + 4 + _u(data, p, 4) > end:
                return
            mend = p + 4 + _u(data, p, 4)
            out.fields.append(Field(p, 4, "int", name + ".len", enc))
            menc = ((p, 4), *enc)
            q = p + 4
            while 0 <= q < mend:
                if kind == "m-str":
                    q = _mcap_str(data, q, mend, name + ".key", menc, out)
                    q = _mcap_str(data, q, mend, name + ".value", menc, out) if q >= 0 else -1
                elif q + 10 <= mend:
                    out.fields += [Field(q, 2, "int", name + ".key"), Field(q + 2, 8, kind[2:], name + ".value")]
                    q += 10
                else:
                    break
            p = mend
        elif kind == "rest":
            if end > p:
                out.fields.append(Field(p, end - p, "str", name, enc))
            p = end
        elif kind == "records":
            if p + 8 > end or p + 8 + _u(data, p, 8) > end:
                return
            n = _u(data, p, 8)
            c0 = where["compression"]
            codec = data[c0 + 4 : c0 + 4 + _u(data, c0, 4)].decode("latin-1")
            size = (where["uncompressed_size"], 8)
            crc = where["uncompressed_crc"]
            lengths = ((p, 8), *enc)
            out.fields.append(Field(p, 8, "int", "records.len", enc))
            out.chunks.append(Chunk(rec, p + 8, p + 8 + n, codec, lengths, size, crc, "mcap"))
            if codec == "":
                out.extend(parse_mcap(data, p + 8, p + 8 + n, (*lengths, size)))
            p += 8 + n
        if p < 0:
            return


def parse_mcap(data: bytes, start: int = 0, end: int | None = None, enc: tuple[tuple[int, int], ...] = ()) -> Parsed:
    """Records of an MCAP file (or of an uncompressed chunk's records) in [start, end)."""
    end = len(data) if end is None else end
    out = Parsed()
    pos = start + len(MCAP_MAGIC) if data[start : start + len(MCAP_MAGIC)] == MCAP_MAGIC else start
    while pos + 9 <= end:
        op, length = data[pos], _u(data, pos + 1, 8)
        cend = pos + 9 + length
        if cend > end:
            break
        out.fields += [Field(pos, 1, "int", "opcode"), Field(pos + 1, 8, "int", "record_length", enc)]
        _mcap_record(data, op, pos + 9, cend, pos, ((pos + 1, 8), *enc), out)
        pos = cend
    return out


def _varint(data: bytes, p: int) -> tuple[int, int]:
    """A sqlite varint at ``p``: (value, offset after it)."""
    v = 0
    for i in range(9):
        b = data[p + i]
        if i == 8:
            return (v << 8) | b, p + 9
        v = (v << 7) | (b & 0x7F)
        if b < 0x80:
            return v, p + i + 1
    raise AssertionError("unreachable")


_SQLITE_HEADER = (
    (16, 2, "page_size"),
    (18, 1, "write_version"),
    (19, 1, "read_version"),
    (20, 1, "reserved"),
    (21, 1, "max_payload_fraction"),
    (22, 1, "min_payload_fraction"),
    (23, 1, "leaf_payload_fraction"),
    (24, 4, "change_counter"),
    (28, 4, "page_count"),
    (32, 4, "freelist_trunk"),
    (36, 4, "freelist_count"),
    (40, 4, "schema_cookie"),
    (44, 4, "schema_format"),
    (52, 4, "largest_root"),
    (56, 4, "text_encoding"),
    (64, 4, "incremental_vacuum"),
    (92, 4, "version_valid_for"),
)


def parse_sqlite(data: bytes) -> Parsed:
    """The header fields, b-tree page headers, cell pointers and record serial types of a sqlite file.

    sqlite integers are big-endian: the fields are marked ``int`` with a ``be.`` name prefix.
    """
    out = Parsed()
    if len(data) < 100:
        return out
    out.fields += [Field(off, size, "int", "be." + name) for off, size, name in _SQLITE_HEADER]
    psize = int.from_bytes(data[16:18], "big")
    psize = 65536 if psize == 1 else psize
    if psize < 512 or psize & (psize - 1):
        return out
    for base in range(0, len(data) - psize + 1, psize):
        h = base + (100 if base == 0 else 0)
        ptype = data[h]
        if ptype not in (2, 5, 10, 13):
            continue
        ncells = int.from_bytes(data[h + 3 : h + 5], "big")
        out.fields += [
            Field(h, 1, "int", "be.page_type"),
            Field(h + 1, 2, "int", "be.first_freeblock"),
            Field(h + 3, 2, "int", "be.cell_count"),
            Field(h + 5, 2, "int", "be.content_start"),
        ]
        hsize = 12 if ptype in (2, 5) else 8
        if hsize == 12:
            out.fields.append(Field(h + 8, 4, "int", "be.right_child"))
        for i in range(min(ncells, (psize - hsize) // 2)):
            cp = h + hsize + 2 * i
            out.fields.append(Field(cp, 2, "int", "be.cell_pointer"))
            cell = base + int.from_bytes(data[cp : cp + 2], "big")
            if ptype != 13 or not base < cell < base + psize - 9:
                continue
            try:
                _, q = _varint(data, cell)  # payload size
                _, q = _varint(data, q)  # rowid
                hdr, r = _varint(data, q)
                stop = min(q + hdr, base + psize)
                while r < stop:
                    if data[r] < 0x80:
                        out.fields.append(Field(r, 1, "serial", "serial_type"))
                    _, r = _varint(data, r)
            except IndexError:
                continue
    return out


PARSERS: dict[str, Callable[[bytes], Parsed]] = {
    "ros1": parse_ros1,
    "mcap": parse_mcap,
    "sqlite": parse_sqlite,
    "yaml": lambda data: Parsed(),
}


# --------------------------------------------------------------------------- mutations
@dataclass
class Ctx:
    """What mutations need besides the bytes: the target's parser and the donor seeds for splicing."""

    kind: str
    donors: list[tuple[str, bytes]]
    work: Path  # a scratch folder (sqlite edits)
    notes: list[str] = field(default_factory=list)  # what the structure-aware ops resolved to

    def parse(self, data: bytes) -> Parsed:
        """Best-effort parse of ``data`` with the target's parser."""
        try:
            return PARSERS[self.kind](data)
        except (IndexError, ValueError, KeyError, struct.error):
            return Parsed()


class Op:
    """One mutation: ``apply`` returns the mutated bytes; ``str`` says what it did."""

    def apply(self, data: bytes, ctx: Ctx) -> bytes:
        """The mutated copy of ``data``."""
        raise NotImplementedError

    def __str__(self) -> str:
        """The mutation as its dataclass repr."""
        return repr(self)


def _at(pos: int, data: bytes, *, inclusive: bool = False) -> int:
    n = len(data) + (1 if inclusive else 0)
    return pos % n if n else 0


@dataclass(frozen=True)
class Flip(Op):
    """Flip one bit."""

    pos: int
    bit: int

    def apply(self, data: bytes, ctx: Ctx) -> bytes:
        """Flip bit ``bit`` of the byte at ``pos``."""
        if not data:
            return data
        p = _at(self.pos, data)
        ctx.notes.append(f"flip bit {self.bit} @{p}")
        return data[:p] + bytes([data[p] ^ (1 << self.bit)]) + data[p + 1 :]


@dataclass(frozen=True)
class SetBytes(Op):
    """Overwrite bytes at a position."""

    pos: int
    value: bytes

    def apply(self, data: bytes, ctx: Ctx) -> bytes:
        """Overwrite ``len(value)`` bytes at ``pos`` (clipped to the end)."""
        if not data:
            return data
        p = _at(self.pos, data)
        v = self.value[: len(data) - p]
        ctx.notes.append(f"set @{p}: {v!r}")
        return data[:p] + v + data[p + len(v) :]


@dataclass(frozen=True)
class Truncate(Op):
    """Cut the file."""

    pos: int

    def apply(self, data: bytes, ctx: Ctx) -> bytes:
        """Keep the bytes before ``pos``."""
        ctx.notes.append(f"truncate @{_at(self.pos, data)} of {len(data)}")
        return data[: _at(self.pos, data)]


@dataclass(frozen=True)
class Insert(Op):
    """Insert a run of bytes (``value`` repeated ``times``)."""

    pos: int
    value: bytes
    times: int

    def apply(self, data: bytes, ctx: Ctx) -> bytes:
        """Insert at ``pos``."""
        p = _at(self.pos, data, inclusive=True)
        ctx.notes.append(f"insert @{p}: {self.value!r} x {self.times}")
        return data[:p] + self.value * self.times + data[p:]


@dataclass(frozen=True)
class Delete(Op):
    """Delete a run of bytes."""

    pos: int
    n: int

    def apply(self, data: bytes, ctx: Ctx) -> bytes:
        """Delete ``n`` bytes at ``pos``."""
        p = _at(self.pos, data)
        ctx.notes.append(f"delete @{p}: {self.n} bytes")
        return data[:p] + data[p + self.n :]


@dataclass(frozen=True)
class Splice(Op):
    """Copy a run of another seed in (inserted or overwriting)."""

    pos: int
    donor: int
    donor_pos: int
    n: int
    overwrite: bool

    def apply(self, data: bytes, ctx: Ctx) -> bytes:
        """Take ``n`` bytes of donor ``donor`` at ``donor_pos``, put them at ``pos``."""
        if not ctx.donors:
            return data
        name, src = ctx.donors[self.donor % len(ctx.donors)]
        s = _at(self.donor_pos, src)
        run = src[s : s + self.n]
        p = _at(self.pos, data, inclusive=True)
        ctx.notes.append(f"splice {name}[{s}:{s + len(run)}] {'over' if self.overwrite else 'into'} @{p}")
        return data[:p] + run + data[p + (len(run) if self.overwrite else 0) :]


def _adjust(data: bytearray, enclosing: Sequence[tuple[int, int]], delta: int, big: bool = False) -> None:
    """Add ``delta`` to each (offset, width) length field (wrapping)."""
    for off, w in enclosing:
        if off + w <= len(data):
            order: Literal["big", "little"] = "big" if big else "little"
            v = (int.from_bytes(data[off : off + w], order) + delta) % (1 << (8 * w))
            data[off : off + w] = v.to_bytes(w, order)


def _pick(fields: Sequence[Field], index: int) -> Field | None:
    return fields[index % len(fields)] if fields else None


@dataclass(frozen=True)
class SetInt(Op):
    """Set an integer field found by parsing (a length, an id, a count, an offset, a time) to a chosen value."""

    index: int
    choice: int
    other: int

    def apply(self, data: bytes, ctx: Ctx) -> bytes:
        """Set the picked field to one of the interesting values for it, or to ``other``."""
        f = _pick([f for f in ctx.parse(data).fields if f.kind in ("int", "off", "serial")], self.index)
        if f is None:
            return data
        big = f.name.startswith("be.")
        if f.kind == "serial":
            value = (0, 1, 2, 4, 6, 7, 8, 9, 10, 12, 13, 14, 15, 0x7F)[self.choice % 14]
            ctx.notes.append(f"{f.name}@{f.offset}: {data[f.offset]} -> {value}")
        else:
            order: Literal["big", "little"] = "big" if big else "little"
            old = int.from_bytes(data[f.offset : f.offset + f.size], order)
            top = (1 << (8 * f.size)) - 1
            values = [0, 1, 2, old + 1, old - 1, old * 2, old // 2, top, top >> 1, (top >> 1) + 1, len(data)]
            values += [len(data) + 1, len(data) - 1, 0xFF, 0xFFFF, 1 << 31, 1 << 40, self.other]
            value = values[self.choice % len(values)] % (top + 1)
            ctx.notes.append(f"{f.name}@{f.offset}: {old} -> {value}")
            return data[: f.offset] + value.to_bytes(f.size, order) + data[f.offset + f.size :]
        return data[: f.offset] + bytes([value]) + data[f.offset + 1 :]


_STRINGS = (b"", b"none", b"bz2", b"lz4", b"zstd", b"cdr", b"ros1", b"ros2msg", b"\xff\xfe\x00", b"/", b"a" * 300)


@dataclass(frozen=True)
class SetStr(Op):
    """Replace a string/bytes field found by parsing, fixing the enclosing lengths or not."""

    index: int
    choice: int
    value: bytes
    fix: bool

    def apply(self, data: bytes, ctx: Ctx) -> bytes:
        """Replace the picked field's bytes with a hostile string, ``value`` or a slice of itself."""
        f = _pick([f for f in ctx.parse(data).fields if f.kind == "str"], self.index)
        if f is None:
            return data
        old = data[f.offset : f.offset + f.size]
        options = (*_STRINGS, self.value, old[: len(old) // 2], old + old, old[::-1])
        new = options[self.choice % len(options)]
        fixed = " (lengths fixed)" if self.fix else ""
        ctx.notes.append(f"{f.name}@{f.offset}: {old[:40]!r} -> {new[:40]!r}{fixed}")
        out = bytearray(data[: f.offset] + new + data[f.offset + f.size :])
        if self.fix:
            _adjust(out, [e for e in f.enclosing if e[0] < f.offset], len(new) - len(old))
        return bytes(out)


_CODECS: dict[str, tuple[Callable[[bytes], bytes], Callable[[bytes], bytes]]] = {}


def _codecs() -> dict[str, tuple[Callable[[bytes], bytes], Callable[[bytes], bytes]]]:
    """codec name -> (decompress, compress), for the chunk codecs of ROS 1 and MCAP."""
    if not _CODECS:
        import lz4.frame
        import zstandard

        from uuvlab.logs.writers.ros1 import ros_lz4

        def same(b: bytes) -> bytes:
            return b

        def unzstd(b: bytes) -> bytes:
            return zstandard.ZstdDecompressor().decompress(b, max_output_size=64 << 20)

        def mcap_lz4(b: bytes) -> bytes:
            return bytes(lz4.frame.compress(b))

        _CODECS.update(
            {
                "none": (same, same),
                "": (same, same),
                "bz2": (bz2.decompress, bz2.compress),
                "lz4": (lz4.frame.decompress, ros_lz4),
                "zstd": (unzstd, zstandard.ZstdCompressor().compress),
                "lz4-mcap": (lz4.frame.decompress, mcap_lz4),
            }
        )
    return _CODECS


@dataclass(frozen=True)
class ChunkEdit(Op):
    """Decompress a chunk, mutate its records (bytes or parsed fields), compress it again.

    The stored length (and the offsets past the chunk) always follow the new payload;
    ``fix_size`` also sets the uncompressed size and the MCAP CRC to the new payload's,
    so the damage is past every check the format has.
    """

    index: int
    inner: tuple[Op, ...]
    fix_size: bool

    def apply(self, data: bytes, ctx: Ctx) -> bytes:
        """The file with the edited chunk."""
        parsed = ctx.parse(data)
        ch = parsed.chunks[self.index % len(parsed.chunks)] if parsed.chunks else None
        codecs = _codecs()
        key = "lz4-mcap" if ch is not None and ch.inner == "mcap" and ch.codec == "lz4" else (ch.codec if ch else "")
        if ch is None or key not in codecs:
            return data
        decompress, compress = codecs[key]
        try:
            plain = decompress(data[ch.start : ch.end])
        except Exception:  # noqa: BLE001 - a chunk damaged by an earlier mutation: nothing to edit
            return data
        inner_ctx = Ctx(ch.inner, ctx.donors, ctx.work)
        for op in self.inner:
            plain = op.apply(plain, inner_ctx)
        ctx.notes.append(f"{ch.codec or 'uncompressed'} chunk@{ch.offset} [{'; '.join(inner_ctx.notes)}]")
        payload = compress(plain)
        delta = len(payload) - (ch.end - ch.start)
        out = bytearray(data[: ch.start] + payload + data[ch.end :])
        _adjust(out, ch.lengths, delta)
        if self.fix_size:
            if ch.size is not None:
                off, w = ch.size
                out[off : off + w] = (len(plain) % (1 << (8 * w))).to_bytes(w, "little")
            if ch.crc is not None:
                out[ch.crc : ch.crc + 4] = zlib.crc32(plain).to_bytes(4, "little")
        if delta:  # absolute offsets past the chunk move with it
            for f in ctx.parse(bytes(out)).fields:
                if f.kind == "off":
                    v = int.from_bytes(out[f.offset : f.offset + 8], "little")
                    if v > ch.offset:
                        out[f.offset : f.offset + 8] = ((v + delta) % (1 << 64)).to_bytes(8, "little")
        return bytes(out)


def fix_mcap_checksums(data: bytes) -> bytes:
    """Recompute the CRCs an MCAP file stores (uncompressed chunks, data section, summary) where not 0."""
    out = bytearray(data)
    parsed = parse_mcap(data)
    for ch in parsed.chunks:
        if ch.codec == "" and ch.crc is not None and _u(out, ch.crc, 4):
            out[ch.crc : ch.crc + 4] = zlib.crc32(out[ch.start : ch.end]).to_bytes(4, "little")
    by_name = {f.name: f for f in parsed.fields}
    if "data_section_crc" in by_name:
        f = by_name["data_section_crc"]
        if _u(out, f.offset, 4):
            out[f.offset : f.offset + 4] = zlib.crc32(out[: f.offset - 9]).to_bytes(4, "little")
    if "summary_crc" in by_name and "summary_start" in by_name:
        f, start = by_name["summary_crc"], _u(out, by_name["summary_start"].offset, 8)
        if _u(out, f.offset, 4) and 0 < start < f.offset:
            out[f.offset : f.offset + 4] = zlib.crc32(out[start : f.offset]).to_bytes(4, "little")
    return bytes(out)


_SQL_VALUES: tuple[object, ...] = (
    None,
    0,
    -1,
    1 << 62,
    -(1 << 63),
    1.5,
    float("inf"),
    float("nan"),
    "",
    "abc",
    "/sim/ground_truth",
    b"",
    b"\x00\xff",
)


@dataclass(frozen=True)
class Sql(Op):
    """Change the database through sqlite itself: a value of another type, a deleted or doubled row, a dropped table."""

    action: int
    table: int
    column: int
    row: int
    value: int
    extra: bytes

    def apply(self, data: bytes, ctx: Ctx) -> bytes:
        """Write ``data`` to a scratch file, run one statement on it, return the file's bytes."""
        scratch = ctx.work / "sql.db3"
        scratch.write_bytes(data)
        try:
            con = sqlite3.connect(scratch, isolation_level=None)
            try:
                self._run(con, ctx.notes)
            finally:
                con.close()
            return scratch.read_bytes()
        except (sqlite3.Error, OverflowError, ValueError):
            return data  # not a database any more (an earlier mutation): no SQL edit
        finally:
            for p in ctx.work.glob("sql.db3*"):
                p.unlink()

    def _run(self, con: sqlite3.Connection, notes: list[str]) -> None:
        tables = [r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table' ORDER BY name")]
        if not tables:
            return
        t = tables[self.table % len(tables)]
        cols = [r[1] for r in con.execute(f'PRAGMA table_info("{t}")')]
        rows = [r[0] for r in con.execute(f'SELECT rowid FROM "{t}"')]
        c = cols[self.column % len(cols)] if cols else "rowid"
        rowid = rows[self.row % len(rows)] if rows else 0
        values = (*_SQL_VALUES, self.extra)
        value = values[self.value % len(values)]
        action = self.action % 7
        statement, params = {
            0: (f'UPDATE "{t}" SET "{c}" = ? WHERE rowid = ?', (value, rowid)),
            1: (f'UPDATE "{t}" SET "{c}" = CAST(? AS TEXT) WHERE rowid = ?', (self.extra or b"\xff", rowid)),
            2: (f'UPDATE "{t}" SET "{c}" = ?', (value,)),
            3: (f'DELETE FROM "{t}" WHERE rowid = ?', (rowid,)),
            4: (f'INSERT INTO "{t}" SELECT * FROM "{t}" WHERE rowid = ?', (rowid,)),
            5: (f'DROP TABLE "{t}"', ()),
            6: (f'UPDATE "{t}" SET "{c}" = ? WHERE rowid = ?', (None, rowid)),
        }[action]
        if action == 6:  # one value damaged in place: a byte flipped (a blob's CDR, a text), or cut short
            old = con.execute(f'SELECT "{c}" FROM "{t}" WHERE rowid = ?', (rowid,)).fetchone()
            if old is None or not isinstance(old[0], bytes | str) or not old[0]:
                return
            raw = old[0] if isinstance(old[0], bytes) else old[0].encode()
            at = self.value % len(raw)
            raw = raw[:at] if self.extra[:1] == b"\x00" else raw[:at] + bytes([raw[at] ^ 0x5A]) + raw[at + 1 :]
            params = (raw if isinstance(old[0], bytes) else raw.decode("utf-8", "replace"), rowid)
        if action == 4:  # a doubled row under a new id: every column but the first (the INTEGER PRIMARY KEY)
            others = ", ".join(f'"{x}"' for x in cols[1:]) or "rowid"
            statement = f'INSERT INTO "{t}" ({others}) SELECT {others} FROM "{t}" WHERE rowid = ?'
        con.execute(statement, params)
        notes.append(f"{statement} {params!r}"[:200])


_YAML_TOKENS = (
    "many",
    "-1",
    "0",
    "1e400",
    ".inf",
    "-.inf",
    ".nan",
    "null",
    "~",
    "",
    "[]",
    "{}",
    "[1, 2]",
    "{a: 1}",
    "5",
    '"5"',
    "true",
    "1180591620717411303424",
    "-9223372036854775809",
    "!!binary aGVsbG8=",
    "&a x",
    "*a",
    "*undefined",
    "!!python/object/apply:os.system ['true']",
    "/etc/passwd",
    "../../etc/passwd",
    "- a",
    "'unterminated",
    "\t",
    "2024-01-01",
)


@dataclass(frozen=True)
class YamlValue(Op):
    """Swap the value of one ``key: value`` line of metadata.yaml for a hostile scalar, nesting or alias bomb."""

    line: int
    choice: int
    depth: int
    text: str

    def apply(self, data: bytes, ctx: Ctx) -> bytes:
        """The YAML with one value replaced (the key and indentation kept)."""
        lines = data.split(b"\n")
        keyed = [i for i, ln in enumerate(lines) if b":" in ln]
        if not keyed:
            return data
        i = keyed[self.line % len(keyed)]
        key = lines[i].split(b":", 1)[0]
        n = len(_YAML_TOKENS)
        pick = self.choice % (n + 4)
        if pick < n:
            value = _YAML_TOKENS[pick]
        elif pick == n:
            value = "[" * self.depth + "]" * self.depth
        elif pick == n + 1:
            value = "{a: " * self.depth + "1" + "}" * self.depth
        elif pick == n + 2:  # an alias bomb: `depth % 10` levels of ten aliases each
            levels = max(1, self.depth % 10)
            bomb = ["&l0 [x, x, x, x, x, x, x, x, x, x]"]
            bomb += [f"&l{k} [" + ", ".join([f"*l{k - 1}"] * 10) + "]" for k in range(1, levels)]
            value = "[" + ", ".join(bomb) + "]"
        else:
            value = self.text
        lines[i] = key + b": " + value.encode("utf-8", "surrogateescape")
        ctx.notes.append(f"line {i + 1}: {key.decode('utf-8', 'replace').strip()}: {value[:60]!r}")
        return b"\n".join(lines)


@dataclass(frozen=True)
class YamlLine(Op):
    """Delete, double, indent or outdent one line of metadata.yaml."""

    line: int
    action: int

    def apply(self, data: bytes, ctx: Ctx) -> bytes:
        """The YAML with one line changed."""
        lines = data.split(b"\n")
        i = self.line % len(lines)
        action = self.action % 4
        if action == 0:
            del lines[i]
        elif action == 1:
            lines.insert(i, lines[i])
        elif action == 2:
            lines[i] = b"  " + lines[i]
        else:
            lines[i] = lines[i][2:] if lines[i].startswith(b"  ") else b"x" + lines[i]
        return b"\n".join(lines)


# --------------------------------------------------------------------------- strategies
def strategies(kind: str) -> Any:
    """The Hypothesis strategy of one example's mutations for a target of ``kind``: (ops, fix_checksums)."""
    from hypothesis import strategies as st

    pos = st.integers(0, 1 << 24)
    interesting = st.sampled_from([b"\x00", b"\xff", b"\x7f", b"\x80", b"\x01", b"\xff\xff\xff\xff", b"\x00" * 4])
    byte_ops = [
        st.builds(Flip, pos, st.integers(0, 7)),
        st.builds(SetBytes, pos, st.one_of(interesting, st.binary(min_size=1, max_size=8))),
        st.builds(Truncate, pos),
        st.builds(Insert, pos, st.binary(min_size=1, max_size=16), st.sampled_from([1, 1, 2, 64, 4096])),
        st.builds(Delete, pos, st.one_of(st.integers(1, 16), st.integers(1, 4096))),
        st.builds(Splice, pos, st.integers(0, 64), pos, st.integers(1, 4096), st.booleans()),
    ]
    ints = st.integers(0, 1 << 16)
    field_ops = [
        st.builds(SetInt, ints, ints, st.integers(0, (1 << 64) - 1)),
        st.builds(SetStr, ints, ints, st.binary(max_size=24), st.booleans()),
    ]
    if kind in ("ros1", "mcap"):
        inner = st.lists(st.one_of(*byte_ops[:5], *field_ops, *field_ops), min_size=1, max_size=3).map(tuple)
        ops = st.one_of(*byte_ops, *field_ops, *field_ops, st.builds(ChunkEdit, ints, inner, st.booleans()))
    elif kind == "sqlite":
        sql = st.builds(Sql, ints, ints, ints, ints, ints, st.binary(max_size=12))
        ops = st.one_of(*byte_ops, field_ops[0], field_ops[0], sql, sql, sql)
    else:  # yaml
        value = st.builds(YamlValue, ints, ints, st.sampled_from([3, 50, 1000, 60000]), st.text(max_size=20))
        ops = st.one_of(*byte_ops[:5], value, value, value, st.builds(YamlLine, ints, ints))
    return st.tuples(st.lists(ops, min_size=1, max_size=4).map(tuple), st.booleans())


def mutate(seed: bytes, ops: Sequence[Op], fix_checksums: bool, ctx: Ctx) -> bytes:
    """Apply ``ops`` in order to ``seed``; for MCAP recompute the checksums after if ``fix_checksums``."""
    data = seed
    ctx.notes.clear()
    for op in ops:
        data = op.apply(data, ctx)
    if fix_checksums and ctx.kind == "mcap":
        try:
            data = fix_mcap_checksums(data)
        except (IndexError, ValueError, struct.error):
            pass
    return data


# --------------------------------------------------------------------------- the child
class _Hang(BaseException):
    """The per-example alarm fired (a BaseException, so a reader's ``except Exception`` cannot eat it)."""


class _BudgetSpent(BaseException):
    """The target's time budget is spent: ends the Hypothesis run (not a failure: it propagates)."""


def _on_alarm(signum: int, frame: FrameType | None) -> None:
    raise _Hang(f"no result within {EXAMPLE_TIMEOUT_S} s")


def _where(tb: TracebackType | None) -> tuple[str, str]:
    """(innermost uuvlab frame, innermost frame) of a traceback, as ``path:line in func``."""
    frames = [f for f in traceback.extract_tb(tb) if f.filename != __file__]
    ours = [f for f in frames if "/uuvlab/" in f.filename and "/tests/" not in f.filename]
    fmt = "{}:{} in {}"

    def short(f: traceback.FrameSummary) -> str:
        name = f.filename.split("/site-packages/")[-1]
        name = str(Path(name).relative_to(REPO)) if name.startswith(str(REPO)) else name
        return fmt.format(name, f.lineno, f.name)

    inner = short(frames[-1]) if frames else "?"
    return (short(ours[-1]) if ours else inner), inner


def check_one(path: Path) -> tuple[str, dict[str, Any] | None]:
    """Open ``path``: the outcome (``ok`` or the LogError class) and None, or what broke the rule."""
    from uuvlab.logs import open_log
    from uuvlab.logs.errors import LogError
    from uuvlab.logs.model import MissionLog

    signal.signal(signal.SIGALRM, _on_alarm)
    signal.alarm(EXAMPLE_TIMEOUT_S)
    started = time.monotonic()
    try:
        log = open_log(path, cache=False)
        if not isinstance(log, MissionLog):
            wrong = {"error": "NotAMissionLog", "message": repr(type(log)), "where": "?", "inner": "?", "traceback": ""}
            return "wrong", wrong
        sum(len(t) for t in log.tables.values())
        log.controller_config()
        [str(i.message) for i in log.issues]
        return ("ok-with-issues" if log.issues else "ok"), None
    except LogError as err:
        return type(err).__name__, None
    except KeyboardInterrupt:
        raise
    except BaseException as err:  # noqa: BLE001 - every other exception breaks the rule: it is the finding
        where, inner = _where(err.__traceback__)
        kind = "Hang" if isinstance(err, _Hang) else type(err).__name__
        return kind, {
            "error": kind,
            "mro": [c.__name__ for c in type(err).__mro__],
            "message": str(err)[:2000],
            "where": where,
            "inner": inner,
            "seconds": round(time.monotonic() - started, 2),
            "traceback": "".join(traceback.format_exception(err))[-8000:],
        }
    finally:
        signal.alarm(0)


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in text)[:80]


def save_finding(out: Path, target: Target, seeds: Path, work_input: Path, record: dict[str, Any]) -> Path:
    """Copy the failing input (the file, or the whole bag folder) and its record into ``out``; return the folder."""
    digest = record["sha256"][:10]
    where = record["where"].split(" in ")[0].replace("/", ".")
    folder = out / "findings" / f"{target.name}-{record['error']}-{_slug(where)}-{digest}"
    folder.mkdir(parents=True, exist_ok=True)
    dest = folder / Path(target.seed).name
    if work_input.is_dir():
        shutil.copytree(work_input, dest, dirs_exist_ok=True)
    else:
        shutil.copyfile(work_input, dest)
    record = {**record, "target": target.name, "input": str(dest)}
    (folder / "finding.json").write_text(json.dumps(record, indent=2))
    return folder


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def child(target: Target, seeds: Path, out: Path, seconds: float, skip: int, max_examples: int) -> None:
    """Fuzz one target until ``seconds`` are spent; record findings (findings.jsonl) and a report.json in ``out``."""
    resource.setrlimit(resource.RLIMIT_AS, (TWO_GIB, TWO_GIB))
    from hypothesis import HealthCheck, Phase, given, settings

    import tests.conftest  # noqa: F401 - registers and loads the suite's profile (derandomised when CI=true)

    work = out / "work"
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    if (seeds / target.seed).is_dir():
        shutil.copytree(seeds / target.seed, work / target.seed)
    else:
        shutil.copyfile(seeds / target.seed, work / target.seed)
    member, opened = work / target.member, work / target.seed
    seed = (seeds / target.member).read_bytes()
    donors = sorted((str(p.relative_to(seeds)), p.read_bytes()) for p in seeds.rglob("*") if p.is_file())
    ctx = Ctx(target.kind, donors, work / "scratch")
    ctx.work.mkdir()
    inflight = out / "inflight.json"
    hard = (out / "watchdog.txt").open("w")
    deadline = time.monotonic() + seconds
    state = {"n": 0, "run": 0, "failed": 0}
    seen: dict[str, dict[str, Any]] = {}
    outcomes: dict[str, int] = {}
    findings = (out / "findings.jsonl").open("a")

    @settings(
        max_examples=max_examples,
        deadline=None,
        phases=[Phase.explicit, Phase.generate],
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(strategies(target.kind))
    def fuzz(example: tuple[tuple[Op, ...], bool]) -> None:
        ops, fix = example
        state["n"] += 1
        if state["n"] <= skip:
            return
        if time.monotonic() > deadline:
            raise _BudgetSpent
        data = mutate(seed, ops, fix, ctx)
        mutation = "; ".join(str(o) for o in ops) + (" + fixed checksums" if fix and target.kind == "mcap" else "")
        mutation += f" => {'; '.join(ctx.notes)}" if ctx.notes else ""
        member.write_bytes(data)
        inflight.write_text(json.dumps({"n": state["n"], "mutation": mutation[:4000], "sha256": _sha(data)}))
        faulthandler.dump_traceback_later(EXAMPLE_TIMEOUT_S + HARD_GRACE_S, exit=True, file=hard)
        try:
            outcome, record = check_one(opened)
        finally:
            faulthandler.cancel_dump_traceback_later()
        inflight.unlink()
        state["run"] += 1
        outcomes[outcome] = outcomes.get(outcome, 0) + 1
        member.write_bytes(seed)
        if record is None:
            return
        state["failed"] += 1
        record.update(n=state["n"], mutation=mutation[:4000], sha256=_sha(data))
        key = f"{record['error']} at {record['where']}"
        if key in seen:
            seen[key]["count"] += 1
            return
        member.write_bytes(data)
        record["dir"] = str(save_finding(out, target, seeds, opened, record))
        member.write_bytes(seed)
        seen[key] = {"count": 1, **{k: record[k] for k in ("error", "message", "where", "inner", "mutation", "dir")}}
        findings.write(json.dumps({"key": key, **record}) + "\n")
        findings.flush()

    try:
        fuzz()
    except _BudgetSpent:
        pass
    findings.close()
    report = {
        "target": target.name,
        "examples": state["n"],
        "run": state["run"],
        "failed": state["failed"],
        "outcomes": outcomes,
        "maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "distinct": seen,
    }
    (out / f"report-{skip}.json").write_text(json.dumps(report, indent=2))
    inflight.unlink(missing_ok=True)


# --------------------------------------------------------------------------- the parent
@dataclass
class TargetResult:
    """What fuzzing one target found: examples run, seconds, peak RSS and the distinct failures."""

    target: str
    examples: int = 0
    seconds: float = 0.0
    maxrss_mb: float = 0.0
    outcomes: dict[str, int] = field(default_factory=dict)
    failures: list[dict[str, Any]] = field(default_factory=list)

    def summary(self) -> str:
        """One paragraph: the counts and one line per distinct failure with its reproducer."""
        head = f"{self.target}: {self.examples} examples in {self.seconds:.0f} s, max RSS {self.maxrss_mb:.0f} MB"
        head += ", outcomes " + ", ".join(f"{k} {v}" for k, v in sorted(self.outcomes.items()))
        lines = [head] + [
            f"  {f['error']} at {f['where']} ({f.get('count', 1)}x): {f['message'][:200]!r}\n"
            f"    mutation: {f['mutation'][:300]}\n    reproducer: {f['dir']}"
            for f in self.failures
        ]
        return "\n".join(lines)


def _child_died(out: Path, target: Target, seeds: Path, done: subprocess.CompletedProcess[str] | None) -> int:
    """Record the in-flight example of a child that died as a finding; return its number (to skip past)."""
    state = json.loads((out / "inflight.json").read_text())
    watchdog = (out / "watchdog.txt").read_text() if (out / "watchdog.txt").exists() else ""
    how = "timeout of the parent" if done is None else f"exit {done.returncode}"
    stderr = "" if done is None else done.stderr[-3000:]
    ours = [ln.strip() for ln in watchdog.splitlines() if "/uuvlab/" in ln and "/tests/" not in ln]
    record = {
        "error": "HardHang" if watchdog.strip() or done is None else "ChildCrash",
        "message": f"the child died ({how})",
        "where": ours[0] if ours else "?",
        "inner": "",
        "traceback": watchdog[-8000:] + stderr,
        "mutation": state["mutation"],
        "sha256": state["sha256"],
        "n": state["n"],
    }
    record["dir"] = str(save_finding(out, target, seeds, out / "work" / target.seed, record))
    with (out / "findings.jsonl").open("a") as fh:
        fh.write(json.dumps({"key": f"{record['error']} at {record['where']}", **record}) + "\n")
    (out / "inflight.json").unlink()
    return int(state["n"])


def run_target(name: str, seeds: Path, out: Path, seconds: float, *, max_examples: int = 10**6) -> TargetResult:
    """Fuzz target ``name`` for ``seconds`` in bounded children; return what they found (reproducers in ``out``)."""
    target = TARGETS[name]
    out.mkdir(parents=True, exist_ok=True)
    result = TargetResult(name)
    started = time.monotonic()
    skip = 0
    for _ in range(MAX_RESTARTS + 1):
        left = seconds - (time.monotonic() - started)
        if left <= 0:
            break
        argv = [sys.executable, "-m", "tests.logs.hostile.fuzz", "--child", name, "--seeds", str(seeds)]
        argv += ["--out", str(out), "--seconds", str(left), "--skip", str(skip), "--max-examples", str(max_examples)]
        limit = left + EXAMPLE_TIMEOUT_S + HARD_GRACE_S + 60
        done: subprocess.CompletedProcess[str] | None
        try:
            done = subprocess.run(argv, cwd=REPO, capture_output=True, text=True, timeout=limit)
        except subprocess.TimeoutExpired:
            done = None
        if (out / "inflight.json").exists():
            skip = _child_died(out, target, seeds, done)
            continue
        if done is None or done.returncode != 0:
            err = "timeout" if done is None else done.stderr[-3000:]
            raise RuntimeError(f"fuzz child for {name} failed outside any example: {err}")
        break
    result.seconds = time.monotonic() - started
    seen: dict[str, dict[str, Any]] = {}
    if (out / "findings.jsonl").exists():
        for line in (out / "findings.jsonl").read_text().splitlines():
            rec = json.loads(line)
            seen.setdefault(rec["key"], {**rec, "count": 0})
    for report in sorted(out.glob("report-*.json")):
        data = json.loads(report.read_text())
        result.examples = max(result.examples, int(data["examples"]))
        result.maxrss_mb = max(result.maxrss_mb, float(data["maxrss_mb"]))
        for outcome, n in data["outcomes"].items():
            result.outcomes[outcome] = result.outcomes.get(outcome, 0) + n
        for key, rec in data["distinct"].items():
            seen.setdefault(key, {**rec, "count": 0})["count"] += rec["count"]
    for rec in seen.values():
        rec["count"] = max(rec["count"], 1)
    result.failures = list(seen.values())
    return result


def budget() -> tuple[float, int]:
    """(seconds, examples) for one target: ``UUVLAB_FUZZ_SECONDS`` split across the targets with no
    example cap where that variable is set, else ``SUITE_EXAMPLES`` examples (time only as a safety bound)."""
    total = os.environ.get("UUVLAB_FUZZ_SECONDS")
    if total:
        return float(total) / len(TARGETS), 10**6
    return SUITE_SAFETY_SECONDS, SUITE_EXAMPLES


def _targets(names: Sequence[str] | None) -> Iterator[str]:
    yield from names or TARGETS


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m tests.logs.hostile.fuzz [--out DIR] [--seconds S] [--target NAME ...]``: fuzz and report."""
    parser = argparse.ArgumentParser(prog="python -m tests.logs.hostile.fuzz", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="findings folder (default: a new temporary folder)")
    parser.add_argument(
        "--seconds",
        type=float,
        default=None,
        help="total seconds (default UUVLAB_FUZZ_SECONDS, else SUITE_EXAMPLES per target)",
    )
    parser.add_argument("--target", action="append", choices=sorted(TARGETS), help="fuzz only these (repeatable)")
    parser.add_argument("--seeds", type=Path, default=None, help=argparse.SUPPRESS)
    parser.add_argument("--child", choices=sorted(TARGETS), help=argparse.SUPPRESS)
    parser.add_argument("--skip", type=int, default=0, help=argparse.SUPPRESS)
    parser.add_argument("--max-examples", type=int, default=10**6, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        child(TARGETS[args.child], args.seeds, args.out, args.seconds, args.skip, args.max_examples)
        return 0
    out = args.out or Path(tempfile.mkdtemp(prefix="uuvlab-fuzz-"))
    seeds = args.seeds or write_seeds(out / "seeds")
    names = list(_targets(args.target))
    seconds, examples = budget()
    if args.seconds is not None:
        seconds, examples = args.seconds / len(names), 10**6
    failed = 0
    for name in names:
        res = run_target(name, seeds, out / name, seconds, max_examples=examples)
        failed += len(res.failures)
        print(res.summary(), flush=True)
    print(f"{failed} distinct failures; reproducers under {out}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())


__all__ = [
    "TARGETS",
    "Ctx",
    "Field",
    "Parsed",
    "Target",
    "TargetResult",
    "budget",
    "fix_mcap_checksums",
    "main",
    "mutate",
    "parse_mcap",
    "parse_ros1",
    "parse_sqlite",
    "run_target",
    "strategies",
    "write_seeds",
]
