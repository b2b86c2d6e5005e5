"""What a log's own index says, read without its messages: for ``uuvlab inspect`` (``mcap info`` speed).

- ROS 1 bag: the index section at ``index_pos`` (connection records and
  chunk info records: per-connection counts, each chunk's time span);
- MCAP file: the summary section (schemas, channels, the Statistics record),
  taken only when the footer points at it and its CRC, when set, matches;
- rosbag2 folder: ``metadata.yaml`` (per-topic counts and types, start, duration).

Standard library only (plus the metadata reader for rosbag2), so the verb
answers without numpy, pandas or rosbags being imported. Whatever is
missing, damaged or inconsistent gives None: the caller reads the log
instead, which reports the damage.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from .detect import check_log_path


@dataclass(frozen=True)
class IndexTopic:
    """One topic as the index lists it."""

    name: str
    msgtype: str
    count: int


@dataclass(frozen=True)
class IndexSummary:
    """A log as its index describes it (nothing here was checked against the messages)."""

    format: str
    #: where the figures come from ("the bag's index", "the MCAP summary", "metadata.yaml")
    source: str
    start_ns: int
    end_ns: int
    topics: tuple[IndexTopic, ...]

    @property
    def message_count(self) -> int:
        """Messages the index promises over all topics."""
        return sum(t.count for t in self.topics)


class _Bad(Exception):
    """Internal: the index is absent or does not parse: read the log instead."""


_U32 = struct.Struct("<I")
ROS1_MAGIC = b"#ROSBAG V2.0\n"
MCAP_MAGIC = b"\x89MCAP0\r\n"


def read_summary(path: Path) -> IndexSummary | None:
    """The index of ``path`` (a .bag, an .mcap, a rosbag2 folder with metadata.yaml), or None."""
    check_log_path(path)  # a FIFO or device is refused before the open would block on it
    try:
        if path.is_dir():
            return _rosbag2(path)
        with path.open("rb") as f:
            head = f.read(len(ROS1_MAGIC))
            if head == ROS1_MAGIC:
                f.seek(0)
                return _ros1(f)
            if head.startswith(MCAP_MAGIC):
                return _mcap(f)
    except (_Bad, OSError, struct.error, UnicodeDecodeError, ValueError, KeyError, IndexError, MemoryError):
        return None
    return None


def _ros1_msgtype(name: str) -> str:
    pkg, _, rest = name.partition("/")
    return name if "/msg/" in name or not rest else f"{pkg}/msg/{rest}"


def _fields(blob: bytes) -> dict[str, bytes]:
    out: dict[str, bytes] = {}
    pos = 0
    while pos < len(blob):
        (n,) = _U32.unpack_from(blob, pos)
        name, sep, value = blob[pos + 4 : pos + 4 + n].partition(b"=")
        if not sep or pos + 4 + n > len(blob):
            raise _Bad("header field")
        out[name.decode("ascii")] = value
        pos += 4 + n
    return out


def _records(data: bytes, pos: int) -> list[tuple[dict[str, bytes], bytes]]:
    out = []
    while pos < len(data):
        (hlen,) = _U32.unpack_from(data, pos)
        header = _fields(data[pos + 4 : pos + 4 + hlen])
        (dlen,) = _U32.unpack_from(data, pos + 4 + hlen)
        body = data[pos + 8 + hlen : pos + 8 + hlen + dlen]
        if len(body) != dlen:
            raise _Bad("record cut short")
        out.append((header, body))
        pos += 8 + hlen + dlen
    return out


def _time(value: bytes) -> int:
    sec, nsec = struct.unpack("<II", value)
    return int(sec) * 1_000_000_000 + int(nsec)


def _ros1(f: BinaryIO) -> IndexSummary:
    """ROS 1: the bag header's index_pos, then the connection and chunk info records after it."""
    header = _bag_header(f.read(1 << 16))
    index_pos = struct.unpack("<Q", header["index_pos"])[0]
    if index_pos == 0:
        raise _Bad("unindexed")
    f.seek(index_pos)
    names: dict[int, tuple[str, str]] = {}
    counts: dict[int, int] = {}
    start, end = None, None
    for h, body in _records(f.read(), 0):
        op = h.get("op", b"\0")[0]
        if op == 7:
            cid = _U32.unpack(h["conn"])[0]
            info = _fields(body)
            names[cid] = (h["topic"].decode(), _ros1_msgtype(info["type"].decode()))
        elif op == 6:
            s, e = _time(h["start_time"]), _time(h["end_time"])
            start, end = min(s, start if start is not None else s), max(e, end if end is not None else e)
            for k in range(0, len(body) - 7, 8):
                cid, n = struct.unpack_from("<II", body, k)
                counts[cid] = counts.get(cid, 0) + n
    if set(counts) - set(names):
        raise _Bad("counts of connections the index does not list")
    return _summary("ros1", "the bag's index", start or 0, end or 0, names, counts)


def _bag_header(first: bytes) -> dict[str, bytes]:
    """The bag header record's fields (it follows the magic line)."""
    (hlen,) = _U32.unpack_from(first, len(ROS1_MAGIC))
    header = _fields(first[len(ROS1_MAGIC) + 4 : len(ROS1_MAGIC) + 4 + hlen])
    if header.get("op") != b"\x03" or len(header.get("index_pos", b"")) != 8:
        raise _Bad("no bag header")
    return header


def _summary(
    fmt: str, source: str, start: int, end: int, names: dict[int, tuple[str, str]], counts: dict[int, int]
) -> IndexSummary:
    by_topic: dict[tuple[str, str], int] = {}
    for cid, (topic, typ) in names.items():
        by_topic[(topic, typ)] = by_topic.get((topic, typ), 0) + counts.get(cid, 0)
    topics = tuple(IndexTopic(t, _ros1_msgtype(m), n) for (t, m), n in sorted(by_topic.items()))
    return IndexSummary(fmt, source, start, end, topics)


def _string(buf: bytes, pos: int) -> tuple[str, int]:
    (n,) = _U32.unpack_from(buf, pos)
    if pos + 4 + n > len(buf):
        raise _Bad("string")
    return buf[pos + 4 : pos + 4 + n].decode(), pos + 4 + n


def _mcap(f: BinaryIO) -> IndexSummary:
    """MCAP: the Header's profile, then the summary section the footer points at (CRC checked)."""
    f.seek(8)
    op, length = struct.unpack("<BQ", f.read(9))
    if op != 0x01:
        raise _Bad("no header record")
    profile, _ = _string(f.read(min(length, 1 << 16)), 0)
    size = f.seek(0, 2)
    f.seek(size - 8 - 29)
    tail = f.read(37)
    fop, flen, start, _offsets, crc = struct.unpack_from("<BQQQI", tail)
    if fop != 0x02 or flen != 20 or tail[-8:] != MCAP_MAGIC or not 8 < start < size - 37:
        raise _Bad("no summary")
    f.seek(start)
    blob = f.read(size - 8 - 29 - start + 1 + 8 + 16)
    if crc and zlib.crc32(blob) != crc:
        raise _Bad("summary CRC")
    return _mcap_records(blob[: size - 8 - 29 - start], "mcap-ros1" if profile == "ros1" else "mcap")


def _mcap_records(blob: bytes, fmt: str) -> IndexSummary:
    schemas: dict[int, str] = {}
    names: dict[int, tuple[str, str]] = {}
    counts: dict[int, int] = {}
    start = end = 0
    stats = False
    pos = 0
    while pos < len(blob):
        op, length = struct.unpack_from("<BQ", blob, pos)
        body = pos + 9
        if op == 0x03:
            sid = struct.unpack_from("<H", blob, body)[0]
            schemas[sid], _ = _string(blob, body + 2)
        elif op == 0x04:
            cid, sid = struct.unpack_from("<HH", blob, body)
            topic, _ = _string(blob, body + 4)
            names[cid] = (topic, schemas.get(sid, ""))
        elif op == 0x0B:
            stats = True
            p = body + 8 + 2 + 4 + 4 + 4 + 4
            start, end = struct.unpack_from("<QQ", blob, p)
            (n,) = _U32.unpack_from(blob, p + 16)
            for k in range(p + 20, p + 20 + n, 10):
                c, m = struct.unpack_from("<HQ", blob, k)
                counts[c] = m
        pos = body + length
    if not stats or set(counts) - set(names):
        raise _Bad("no statistics")
    return _summary(fmt, "the MCAP summary", start, end, names, counts)


def _rosbag2(folder: Path) -> IndexSummary:
    """rosbag2: metadata.yaml's topics, counts, start and duration (its storage files not opened)."""
    from .readers.metadata import load_metadata

    mfile = folder / "metadata.yaml"
    if not mfile.is_file():
        raise _Bad("no metadata.yaml")
    try:
        meta = load_metadata(mfile)
    except Exception as err:  # noqa: BLE001 - any refusal means: read the bag instead, which reports it
        raise _Bad(str(err)) from None
    if meta.start_ns is None or meta.duration_ns is None or not meta.topics:
        raise _Bad("no start or duration")
    storage = {Path(p).suffix for p in meta.relative_file_paths or ()}
    fmt = "ros2-sqlite3" if storage == {".db3"} else "ros2-mcap" if storage == {".mcap"} else "ros2"
    names = {k: (t.name or "", t.type or "") for k, t in enumerate(meta.topics)}
    counts = {k: t.message_count for k, t in enumerate(meta.topics)}
    return _summary(fmt, "metadata.yaml", meta.start_ns, meta.start_ns + meta.duration_ns, names, counts)
