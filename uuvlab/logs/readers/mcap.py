"""MCAP files (ros1 and ros2 profiles; also rosbag2's mcap storage), read in file order.

The records are walked front to back (the summary only tells the channels
up front and, in its Statistics, how many messages each should hold), so a
file without summary or index still reads, and a truncated or damaged file
yields the messages before the damage. Chunk CRCs are checked.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

import lz4.frame
import zstandard
from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Channel, Header, Schema
from mcap.stream_reader import CRCValidationError, StreamReader
from rosbags.typesys.msg import normalize_msgtype

from ..errors import LogCorruptError, LogFormatError
from ..issues import LogIssue
from .base import Connection, RawLog, RawMessageTuple, salvage

_MAX_NS = 2**63 - 1
_SCHEMA_FORMATS = {"ros1msg": "msg", "ros2msg": "msg", "ros2idl": "idl"}
# What the mcap package (and the zstd/lz4 codecs under it) raise on damaged input.
_DAMAGE = (
    McapError,
    CRCValidationError,
    struct.error,
    EOFError,
    ValueError,
    KeyError,
    IndexError,
    UnicodeDecodeError,
    OSError,
    RuntimeError,
    MemoryError,
    OverflowError,
    AssertionError,
    zstandard.ZstdError,
)


def _connection(channel: Channel, schemas: dict[int, Schema]) -> Connection:
    schema = schemas.get(channel.schema_id)
    if schema is None:
        return Connection(channel.id, channel.topic, "", "", "", channel.message_encoding)
    fmt = _SCHEMA_FORMATS.get(schema.encoding, "")
    text = schema.data.decode("utf-8", "replace") if fmt else ""
    return Connection(
        channel.id,
        channel.topic,
        normalize_msgtype(schema.name) if schema.name else "",
        text,
        fmt,
        channel.message_encoding,
    )


def open_mcap(path: Path, fmt: str | None = None, *, source: Path | None = None) -> RawLog:
    """Open an MCAP file; ``fmt`` overrides the format name (rosbag2 storage).

    ``source`` is the path errors name when ``path`` is a temporary copy.
    """
    shown = source or path
    try:
        f: BinaryIO = path.open("rb")
    except OSError as err:
        raise LogFormatError(shown, f"cannot be read: {err.strerror or err}") from err
    raw = RawLog(path=shown, format=fmt or "mcap", connections={}, iterate=lambda: iter(()))
    raw.closers.append(f.close)
    _scan_header(f, raw, shown)
    _prescan(f, raw)

    def iterate() -> Iterator[RawMessageTuple]:
        f.seek(0)
        data = f.read()
        yield from _walk(memoryview(data), raw, shown)

    raw.iterate = iterate
    return raw


_OP_HEADER, _OP_FOOTER, _OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06
_OP_STATISTICS = 0x0B
_REC = struct.Struct("<BQ")
_MSG = struct.Struct("<HIQQ")
_CHUNK_HEAD = struct.Struct("<QQQI")
_U16, _U32, _U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")
_MAGIC = b"\x89MCAP0\r\n"


class _Cut(Exception):
    """Internal: a record runs past the end of its buffer or is malformed."""


def _string(buf: memoryview, pos: int) -> tuple[str, int]:
    (n,) = _U32.unpack_from(buf, pos)
    end = pos + 4 + n
    if end > len(buf):
        raise _Cut("string past the end of its record")
    return bytes(buf[pos + 4 : end]).decode("utf-8"), end


def _decompress(kind: str, body: bytes, size: int) -> bytes:
    if kind == "":
        return body
    if kind == "zstd":
        out: bytes = zstandard.ZstdDecompressor().decompress(body, max_output_size=size)
        return out
    if kind == "lz4":
        plain: bytes = lz4.frame.decompress(body)
        return plain
    raise _Cut(f"chunk compression {kind!r} is not supported")


def _walk(
    top: memoryview, raw: RawLog, shown: Path, issues: list[LogIssue] | None = None, emit: bool = True
) -> Iterator[RawMessageTuple]:
    """The messages of an MCAP file in file order, chunks opened in place.

    A direct walk over the records (the mcap package's StreamReader builds an
    object per record, several times slower); every record is skipped by its
    declared length, so unknown and padded records read as the spec asks.
    One loop reads the file's records and, in the middle of them, a chunk's:
    at a Chunk it switches to the chunk's records and back when they end.
    """
    conns = raw.connections
    schemas: dict[int, tuple[str, str, bytes]] = {}
    read = 0
    buf, pos, end = top, len(_MAGIC), len(top)
    resume = 0  # where the file's records go on after the open chunk; 0: no chunk open (no record starts at 0)
    where = "at the start"
    try:
        if bytes(top[:8]) != _MAGIC:
            raise _Cut("bad magic")
        while True:
            if not resume:
                where = f"at byte {pos}"
            elif pos >= end:  # the chunk's records are done: back to the file's
                buf, pos, end, resume = top, resume, len(top), 0
                continue
            if pos + 9 > end:
                raise _Cut("record cut inside a chunk" if resume else "file ends before its footer")
            op, length = _REC.unpack_from(buf, pos)
            body = pos + 9
            nxt = body + length
            if nxt > end:
                raise _Cut("record runs past its chunk" if resume else "record runs past the end of the file")
            if op == _OP_MESSAGE:
                cid, _seq, log_time, _pub = _MSG.unpack_from(buf, body)
                if log_time > _MAX_NS:
                    raise _Cut(f"message log time {log_time} ns is not an int64")
                read += 1
                if emit:
                    yield cid, log_time, bytes(buf[body + 22 : nxt])
            elif op == _OP_CHANNEL:
                _channel(buf, body, conns, schemas)
            elif op == _OP_SCHEMA:
                _schema(buf, body, schemas)
            elif resume:
                pass  # inside a chunk only schemas, channels and messages count
            elif op == _OP_CHUNK:
                buf, pos, resume = _chunk_records(buf, body, nxt), 0, nxt
                end = len(buf)
                continue
            elif op == _OP_STATISTICS:
                _statistics(buf, body, raw)
            elif op == _OP_FOOTER:
                if bytes(buf[nxt : nxt + 8]) != _MAGIC:
                    raise _Cut("no closing magic after the footer")
                return
            pos = nxt
    except (_Cut, struct.error, UnicodeDecodeError, zstandard.ZstdError, RuntimeError, ValueError) as err:
        # lz4 raises RuntimeError on damaged frames
        salvage(shown, raw.issues if issues is None else issues, read, err, where)


def _chunk_records(buf: memoryview, body: int, nxt: int) -> memoryview:
    """The records of the Chunk record at ``body`` (ending at ``nxt``), decompressed and CRC-checked."""
    _st, _et, size, crc = _CHUNK_HEAD.unpack_from(buf, body)
    kind, p = _string(buf, body + 28)
    (rlen,) = _U64.unpack_from(buf, p)
    if p + 8 + rlen > nxt:
        raise _Cut("chunk records run past the chunk")
    inner = _decompress(kind, bytes(buf[p + 8 : p + 8 + rlen]), size)
    if len(inner) != size:
        raise _Cut("chunk size differs from its header")
    if crc and zlib.crc32(inner) != crc:
        raise _Cut("chunk CRC mismatch")
    return memoryview(inner)


def _schema(buf: memoryview, pos: int, schemas: dict[int, tuple[str, str, bytes]]) -> None:
    (sid,) = _U16.unpack_from(buf, pos)
    name, p = _string(buf, pos + 2)
    enc, p = _string(buf, p)
    (n,) = _U32.unpack_from(buf, p)
    schemas.setdefault(sid, (name, enc, bytes(buf[p + 4 : p + 4 + n])))


def _channel(
    buf: memoryview, pos: int, conns: dict[int, Connection], schemas: dict[int, tuple[str, str, bytes]]
) -> None:
    cid, sid = struct.unpack_from("<HH", buf, pos)
    if cid in conns:
        return
    topic, p = _string(buf, pos + 4)
    enc, p = _string(buf, p)
    name, senc, sdata = schemas.get(sid, ("", "", b""))
    fmt = _SCHEMA_FORMATS.get(senc, "")
    conns[cid] = Connection(
        cid, topic, normalize_msgtype(name) if name else "", sdata.decode("utf-8", "replace") if fmt else "", fmt, enc
    )


def _statistics(buf: memoryview, pos: int, raw: RawLog) -> None:
    # message_count u64, schema_count u16, channel_count u32, attachment_count u32,
    # metadata_count u32, chunk_count u32, start u64, end u64, then map<u16, u64>
    p = pos + 8 + 2 + 4 + 4 + 4 + 4 + 8 + 8
    (n,) = _U32.unpack_from(buf, p)
    p += 4
    promised: dict[str, int] = {}
    for _ in range(n // 10):
        cid, count = struct.unpack_from("<HQ", buf, p)
        p += 10
        c = raw.connections.get(cid)
        if c is not None:
            promised[c.topic] = promised.get(c.topic, 0) + count
    raw.promised.update(promised)


def _prescan(f: BinaryIO, raw: RawLog) -> None:
    """Know every channel before the messages: from the summary, else from a pass over the records.

    The topic map is chosen from the full topic list, so it must be known
    before the first message is decoded.
    """
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    try:
        f.seek(0)  # SeekingReader checks the magic where the file stands
        summary = SeekingReader(f).get_summary()
    except _DAMAGE:
        summary = None
    if summary is not None and summary.channels:
        schemas, channels = dict(summary.schemas), dict(summary.channels)
    else:
        # no summary: one quick pass over the records for the Channel records
        f.seek(0)
        try:
            for _ in _walk(memoryview(f.read()), raw, raw.path, issues=[], emit=False):
                pass
        except LogCorruptError:
            pass  # the message pass reports the damage
    for cid, ch in channels.items():
        raw.connections.setdefault(cid, _connection(ch, schemas))
    f.seek(0)


def _scan_header(f: BinaryIO, raw: RawLog, shown: Path) -> None:
    """Read the Header record: the profile picks the format name of a plain MCAP."""
    try:
        reader = StreamReader(f, record_size_limit=1 << 30)
        first = next(iter(reader.records), None)
    except _DAMAGE as err:
        raise LogFormatError(shown, f"is not a readable MCAP file ({type(err).__name__}: {err})") from err
    if not isinstance(first, Header):
        raise LogFormatError(shown, "MCAP file does not start with a Header record")
    if raw.format == "mcap":
        if first.profile == "ros1":
            raw.format = "mcap-ros1"
        elif first.profile not in ("ros2", ""):
            raw.issues.append(
                LogIssue("profile", f"MCAP profile {first.profile!r} is not ros1/ros2: decoding by channel encoding")
            )
