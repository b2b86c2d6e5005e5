"""MCAP files (ros1 and ros2 profiles; also rosbag2's mcap storage), read in file order.

The records are walked front to back (the summary only tells the channels
up front and, in its Statistics, how many messages each should hold), so a
file without summary or index still reads, and a truncated or damaged file
yields the messages before the damage. Chunk CRCs are checked; the summary is
checked (CRC, structure) before its channels are taken.

The walk is direct over the records (the mcap package's StreamReader builds an
object per record, several times slower); every record is skipped by its
declared length, so unknown and padded records read as the spec asks. One
loop reads the file's records and, in the middle of them, a chunk's: at a
Chunk it switches to the chunk's records and back when they end.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

import zstandard
from mcap.exceptions import McapError
from mcap.records import Header
from mcap.stream_reader import CRCValidationError, StreamReader
from rosbags.typesys.msg import normalize_msgtype

from ..errors import LogCorruptError, LogFormatError
from ..issues import LogIssue
from .base import Connection, RawLog, RawMessageTuple, drop_pages, map_file, salvage
from .inflate import InflateError, inflate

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
    stop = _prescan(f, raw)

    def iterate() -> Iterator[RawMessageTuple]:
        yield from _walk(map_file(f), raw, stop=stop)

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


def _walk(
    top: memoryview, raw: RawLog, issues: list[LogIssue] | None = None, emit: bool = True, stop: int = 0
) -> Iterator[RawMessageTuple]:
    """The messages of an MCAP file in file order, chunks opened in place (see the module docstring).

    ``stop``: where the data section ends (the summary start of a file whose
    footer was found); the walk ends there. 0: walk to the footer.
    """
    conns = raw.connections
    schemas: dict[int, tuple[str, str, bytes]] = {}
    read = 0
    limit = stop or len(top)
    buf, pos, end = top, len(_MAGIC), limit
    resume = 0  # where the file's records go on after the open chunk; 0: no chunk open (no record starts at 0)
    where = "at the start"
    try:
        if bytes(top[:8]) != _MAGIC:
            raise _Cut("bad magic")
        while True:
            if not resume:
                if pos == stop:
                    return
                where = f"at byte {pos}"
            elif pos >= end:  # the chunk's records are done: back to the file's
                buf, pos, end, resume = top, resume, limit, 0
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
        salvage(raw.path, raw.issues if issues is None else issues, read, err, where)


_MCAP_COMPRESSIONS = frozenset({"", "lz4", "zstd"})


def _chunk_records(buf: memoryview, body: int, nxt: int) -> memoryview:
    """The records of the Chunk record at ``body`` (ending at ``nxt``), decompressed and CRC-checked."""
    _st, _et, size, crc = _CHUNK_HEAD.unpack_from(buf, body)
    kind, p = _string(buf, body + 28)
    (rlen,) = _U64.unpack_from(buf, p)
    if p + 8 + rlen > nxt:
        raise _Cut("chunk records run past the chunk")
    if kind not in _MCAP_COMPRESSIONS:  # inflate() knows ROS 1's bz2 too, MCAP defines only these
        raise _Cut(f"chunk compression {kind!r} is not an MCAP compression")
    try:
        inner = (
            bytes(buf[p + 8 : p + 8 + rlen]) if kind == "" else inflate(kind, bytes(buf[p + 8 : p + 8 + rlen]), size)
        )
    except InflateError as err:
        raise _Cut(str(err)) from None
    if len(inner) != size:
        raise _Cut("chunk size differs from its header")
    if crc and zlib.crc32(inner) != crc:
        raise _Cut("chunk CRC mismatch")
    drop_pages(buf, body, nxt)  # inflated (or copied): the chunk's mapped bytes are done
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


def _prescan(f: BinaryIO, raw: RawLog) -> int:
    """Know every channel before the messages: from the summary, else from a pass over the data section.

    The topic map is chosen from the full topic list, so it must be known
    before the first message is decoded. The summary is taken only when its
    CRC (if any) matches and it agrees with the data section's structure;
    otherwise the channels are rebuilt from the data section and an issue
    says so. Returns where the data section ends (0: no footer found).
    """
    size = f.seek(0, 2)
    stop, trusted = _summary(f, raw, size)
    if not trusted or not raw.connections:
        f.seek(0)
        try:
            for _ in _walk(map_file(f), raw, issues=[], emit=False, stop=stop):
                pass
        except LogCorruptError:
            pass  # the message pass reports the damage
        raw.promised.clear()  # counts from an untrusted summary are not promises
    f.seek(0)
    return stop


_FOOTER = struct.Struct("<BQQQI")  # op, length 20, summary_start, summary_offset_start, summary_crc
_SUMMARY_OPS = {_OP_SCHEMA, _OP_CHANNEL, _OP_STATISTICS, 0x08, 0x0A, 0x0D}  # + chunk/attachment/metadata indexes
_OP_SUMMARY_OFFSET = 0x0E


def _summary(f: BinaryIO, raw: RawLog, size: int) -> tuple[int, bool]:
    """(data section end, whether the summary was taken) from the footer and the summary section."""
    tail_at = size - _FOOTER.size - len(_MAGIC)
    if tail_at < len(_MAGIC):
        return 0, False
    f.seek(tail_at)
    tail = f.read(_FOOTER.size + len(_MAGIC))
    op, length, start, offsets, crc = _FOOTER.unpack_from(tail)
    if op != _OP_FOOTER or length != 20 or tail[-8:] != _MAGIC:
        return 0, False  # no footer (truncated, still being written): the walk reports it
    if start == 0:
        return 0, False  # no summary
    if not len(_MAGIC) < start <= tail_at or not (offsets == 0 or start <= offsets <= tail_at):
        _distrust(raw, "its footer points outside the file")
        return 0, False
    f.seek(start)
    blob = memoryview(f.read(tail_at + 1 + 8 + 16 - start))
    if crc and zlib.crc32(blob) != crc:
        _distrust(raw, "its CRC does not match")
        return start, False
    try:
        why = _take_summary(f, blob, (offsets or tail_at) - start, tail_at - start, start, raw)
    except (_Cut, struct.error, UnicodeDecodeError) as err:
        why = f"it is malformed ({err})"
    if why:
        _distrust(raw, why)
        raw.connections.clear()
        return start, False
    return start, True


def _distrust(raw: RawLog, why: str) -> None:
    raw.issues.append(
        LogIssue("summary-damaged", f"the MCAP summary is not used ({why}): channels rebuilt from the data section")
    )


def _take_summary(f: BinaryIO, blob: memoryview, offsets: int, end: int, start: int, raw: RawLog) -> str:
    """Read the summary records into ``raw``; a reason it disagrees with the data section, or "" if it agrees."""
    schemas: dict[int, tuple[str, str, bytes]] = {}
    stats: list[int] = []
    chunk_channels: set[int] = set()
    pos = 0
    while pos < end:
        op, length = _REC.unpack_from(blob, pos)
        body, nxt = pos + 9, pos + 9 + length
        if nxt > end or (op != _OP_SUMMARY_OFFSET if pos >= offsets else op not in _SUMMARY_OPS and op < 0x80):
            return f"a record of opcode 0x{op:02x} at byte {start + pos} does not belong in it"
        if op == _OP_SCHEMA:
            _schema(blob, body, schemas)
        elif op == _OP_CHANNEL:
            _channel(blob, body, raw.connections, schemas)
        elif op == _OP_STATISTICS:
            stats.append(body)
        elif op == 0x08:
            why = _chunk_index(f, blob, body, start, chunk_channels)
            if why:
                return why
        pos = nxt
    return _check_summary(blob, stats, schemas, chunk_channels, raw)


def _chunk_index(f: BinaryIO, blob: memoryview, body: int, start: int, channels: set[int]) -> str:
    """Check a Chunk Index against the chunk it points at; collect the channels it indexes."""
    at, length, n = struct.unpack_from("<QQI", blob, body + 16)
    if at + length > start:
        return f"a chunk index points at byte {at}, beyond the data section"
    f.seek(at)
    head = f.read(9)
    if len(head) < 9 or _REC.unpack(head) != (_OP_CHUNK, length - 9):
        return f"a chunk index points at byte {at}, where no chunk of its length starts"
    for p in range(body + 36, body + 36 + n - 9, 10):
        channels.add(_U16.unpack_from(blob, p)[0])
    return ""


def _check_summary(
    blob: memoryview, stats: list[int], schemas: dict[int, tuple[str, str, bytes]], chunked: set[int], raw: RawLog
) -> str:
    conns = raw.connections
    if chunked - set(conns):
        return f"the chunks hold channel(s) {sorted(chunked - set(conns))} it does not list"
    if len(stats) > 1:
        return "it holds several Statistics records"
    if stats:
        nschema, nchan = struct.unpack_from("<HI", blob, stats[0] + 8)
        if nchan != len(conns) or nschema != len(schemas):
            return (
                f"its statistics count {nchan} channels and {nschema} schemas, it lists {len(conns)} and {len(schemas)}"
            )
        _statistics(blob, stats[0], raw)
    return ""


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
