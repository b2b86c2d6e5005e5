"""ROS 1 bags (v2.0; uncompressed, bz2 and lz4 chunks), read sequentially in file order.

The index at the end of the bag only tells how many messages each connection
should hold; messages are read by walking the records, so a bag whose
recorder was killed before it wrote the index (``index_pos`` 0) or whose tail
is damaged still yields every message before the damage.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from pathlib import Path

from rosbags.typesys.msg import normalize_msgtype

from ..errors import LogCorruptError, LogFormatError
from ..issues import LogIssue
from .base import Connection, RawLog, RawMessageTuple, drop_pages, map_file, salvage
from .inflate import InflateError, inflate

MAGIC = b"#ROSBAG V2.0\n"
OP_MSGDATA, OP_BAGHEADER, OP_IDXDATA, OP_CHUNK, OP_CHUNK_INFO, OP_CONNECTION = 2, 3, 4, 5, 6, 7
_U32 = struct.Struct("<I")
_TIME = struct.Struct("<II")
# a record header or chunk bigger than this is damage, not data
_MAX_RECORD = 1 << 31

_COMPRESSIONS = ("none", "bz2", "lz4")

# A message data record as rosbag and rosbags write it: header length 38, the fields op, conn,
# time in one of two orders, then the data length. Read with one unpack; anything else takes
# the general parse (``_record``), so only the speed depends on the writer.
_FAST = struct.Struct("<I8s9sI9sIII")
_FAST_OP_FIRST = (38, b"\x04\x00\x00\x00op=\x02", b"\t\x00\x00\x00conn=", b"\r\x00\x00\x00time=")
_FAST_CONN_FIRST = struct.Struct("<I9sI8s9sIII")
_CONN_FIRST = (38, b"\t\x00\x00\x00conn=", b"\x04\x00\x00\x00op=\x02", b"\r\x00\x00\x00time=")


class _Damage(Exception):
    """Internal: the record walk hit bytes that are not a valid record."""


def _fields(blob: bytes) -> dict[str, bytes]:
    """Parse a record header (``len name=value`` fields) into a dict."""
    out: dict[str, bytes] = {}
    pos, end = 0, len(blob)
    while pos < end:
        if pos + 4 > end:
            raise _Damage("header field size cut short")
        (size,) = _U32.unpack_from(blob, pos)
        pos += 4
        if pos + size > end:
            raise _Damage("header field longer than its header")
        name, sep, value = blob[pos : pos + size].partition(b"=")
        if not sep:
            raise _Damage("header field without '='")
        out[name.decode("ascii", "replace")] = value
        pos += size
    return out


def _record(buf: memoryview, pos: int, allow_short: bool = False) -> tuple[dict[str, bytes], int, int, int]:
    """Parse the record at ``pos``: (header fields, data start, data end, next pos).

    ``allow_short``: a record whose data runs past the end of ``buf`` is
    returned cut at the end (for salvaging an uncompressed chunk).
    """
    end = len(buf)
    if pos + 4 > end:
        raise _Damage("record cut short")
    (hlen,) = _U32.unpack_from(buf, pos)
    if hlen > _MAX_RECORD or pos + 4 + hlen + 4 > end:
        raise _Damage("record header cut short")
    header = _fields(bytes(buf[pos + 4 : pos + 4 + hlen]))
    dpos = pos + 4 + hlen
    (dlen,) = _U32.unpack_from(buf, dpos)
    if dpos + 4 + dlen > end:
        if allow_short:
            return header, dpos + 4, end, end
        raise _Damage("record data cut short")
    return header, dpos + 4, dpos + 4 + dlen, dpos + 4 + dlen


def _op(header: dict[str, bytes]) -> int:
    op = header.get("op")
    if op is None or len(op) != 1:
        raise _Damage("record without an op code")
    return op[0]


def _u32(header: dict[str, bytes], name: str) -> int:
    value = header.get(name)
    if value is None or len(value) != 4:
        raise _Damage(f"record field {name!r} missing or malformed")
    n: int = _U32.unpack(value)[0]
    return n


def _connection(header: dict[str, bytes], data: bytes) -> Connection:
    """A Connection from a connection record (header + its data header)."""
    cid = _u32(header, "conn")
    topic = header.get("topic", b"").decode("utf-8", "replace")
    info = _fields(data)
    msgtype = normalize_msgtype(info.get("type", b"").decode("utf-8", "replace"))
    msgdef = info.get("message_definition", b"").decode("utf-8", "replace")
    return Connection(cid, topic, msgtype, msgdef, "msg" if msgdef else "", "ros1")


def _read_index(buf: memoryview, path: Path) -> tuple[dict[int, int] | None, list[LogIssue], dict[int, Connection]]:
    """Message counts per connection from the bag's index, and the index's connections."""
    issues: list[LogIssue] = []
    header, _, _, _ = _record(buf, len(MAGIC))
    if _op(header) != OP_BAGHEADER:
        raise _Damage("first record is not the bag header")
    index_pos = struct.unpack("<Q", header.get("index_pos", b"\0" * 8))[0]
    if index_pos == 0:
        issues.append(
            LogIssue("unindexed", "the bag has no index (recording not closed?): messages read by walking the file")
        )
        return None, issues, {}
    counts: dict[int, int] = {}
    conns: dict[int, Connection] = {}
    if index_pos > len(buf):  # == len: an empty index, as a bag with no messages has
        issues.append(
            LogIssue(
                "index-damaged",
                f"the bag's index position {index_pos} lies beyond its end "
                f"({len(buf)} bytes, truncated?): messages read by walking the file",
            )
        )
        return None, issues, {}
    try:
        pos = index_pos
        while pos < len(buf):
            header, d0, d1, pos = _record(buf, pos)
            op = _op(header)
            if op == OP_CONNECTION:
                conn = _connection(header, bytes(buf[d0:d1]))
                conns[conn.cid] = conn
            elif op == OP_CHUNK_INFO:
                data = bytes(buf[d0:d1])
                for i in range(0, len(data) - 7, 8):
                    cid, n = struct.unpack_from("<II", data, i)
                    counts[cid] = counts.get(cid, 0) + n
    except _Damage as err:
        issues.append(LogIssue("index-damaged", f"the bag's index is damaged ({err}): counts not checked"))
        return None, issues, conns
    return counts, issues, conns


def open_ros1(path: Path) -> RawLog:
    """Open a ROS 1 bag; messages are yielded in file order."""
    try:
        with path.open("rb") as f:
            buf = map_file(f)
    except (OSError, ValueError) as err:
        raise LogFormatError(path, f"cannot be read: {getattr(err, 'strerror', None) or err}") from err
    if bytes(buf[: len(MAGIC)]) != MAGIC:
        raise LogFormatError(path, "is not a ROS 1 bag v2.0 (bad magic line)")
    try:
        promised, issues, index_conns = _read_index(buf, path)
    except _Damage as err:
        raise LogCorruptError(path, f"bag header unreadable: {err}") from err
    conns: dict[int, Connection] = dict(index_conns)
    raw = RawLog(path=path, format="ros1", connections=conns, iterate=lambda: iter(()), issues=issues)
    for cid, n in (promised or {}).items():
        if cid in conns:
            raw.promised[conns[cid].topic] = raw.promised.get(conns[cid].topic, 0) + n
    raw.iterate = lambda: _Walk(buf, path, conns, issues).messages()
    # an unindexed bag keeps its connection records inside the chunks: find
    # them up front so that inspect and the decoder know every topic
    _collect_connections(buf, conns)
    return raw


class _Walk:
    """One pass over a bag's records in file order; damage ends it with a salvage finding."""

    def __init__(self, buf: memoryview, path: Path, conns: dict[int, Connection], issues: list[LogIssue]) -> None:
        self.buf = buf
        self.path = path
        self.conns = conns
        self.issues = issues
        self.read = 0

    def messages(self) -> Iterator[RawMessageTuple]:
        """(connection id, log time ns, data) of every message, chunks opened on the way."""
        buf = self.buf
        where = "at the start"
        try:
            header, _, _, pos = _record(buf, len(MAGIC))  # bag header (padded to 4 KiB)
            while pos < len(buf):
                where = f"at byte {pos}"
                header, d0, d1, pos = _record(buf, pos, allow_short=True)
                op = _op(header)
                if op == OP_CHUNK:
                    yield from self._chunk(header, d0, d1, cut=d1 == len(buf) and pos == len(buf))
                    drop_pages(buf, d0, d1)
                elif op == OP_CONNECTION:
                    conn = _connection(header, bytes(buf[d0:d1]))
                    self.conns.setdefault(conn.cid, conn)
                elif op == OP_MSGDATA:
                    sec, nsec = _TIME.unpack(header["time"])
                    self.read += 1
                    yield _u32(header, "conn"), sec * 1_000_000_000 + nsec, bytes(buf[d0:d1])
                # index data and chunk info records carry nothing new
        except (_Damage, OSError, ValueError, KeyError, struct.error, EOFError, RuntimeError) as err:
            # lz4/bz2 raise RuntimeError/OSError/ValueError on damaged chunks
            salvage(self.path, self.issues, self.read, err, where)

    def _chunk(self, header: dict[str, bytes], d0: int, d1: int, cut: bool) -> Iterator[RawMessageTuple]:
        """The messages of one chunk record (data ``buf[d0:d1]``; ``cut``: the file ends inside it)."""
        chunk, short = _chunk_data(header, self.buf[d0:d1], cut)
        cpos, end = 0, len(chunk)
        fast, slow = _FAST.unpack_from, _FAST_CONN_FIRST.unpack_from
        while cpos < end:
            if cpos + 46 <= end:
                hl, a, b, cid, c, sec, nsec, dlen = fast(chunk, cpos)
                if (hl, a, b, c) != _FAST_OP_FIRST:
                    hl, a, cid, b, c, sec, nsec, dlen = slow(chunk, cpos)
                    if (hl, a, b, c) != _CONN_FIRST:
                        hl = 0
                if hl and cpos + 46 + dlen <= end:
                    self.read += 1
                    yield cid, sec * 1_000_000_000 + nsec, bytes(chunk[cpos + 46 : cpos + 46 + dlen])
                    cpos += 46 + dlen
                    continue
            cpos, msg = self._record_in_chunk(chunk, cpos, short)
            if msg is not None:
                yield msg
        if short:  # cut on a record boundary: every record read, the chunk still incomplete
            raise _Damage("file ends inside a chunk")

    def _record_in_chunk(self, chunk: memoryview, cpos: int, short: bool) -> tuple[int, RawMessageTuple | None]:
        """Parse one record of a chunk the general way: the next position, and the message if it is one."""
        try:
            h, c0, c1, cpos = _record(chunk, cpos)
        except _Damage:
            if short:  # an uncompressed chunk cut by truncation: keep its whole records
                raise _Damage("file ends inside a chunk") from None
            raise
        cop = _op(h)
        if cop == OP_MSGDATA:
            cid = _u32(h, "conn")
            t = h.get("time")
            if t is None or len(t) != 8:
                raise _Damage("message without a valid time")
            sec, nsec = _TIME.unpack(t)
            self.read += 1
            return cpos, (cid, sec * 1_000_000_000 + nsec, bytes(chunk[c0:c1]))
        if cop == OP_CONNECTION:
            conn = _connection(h, bytes(chunk[c0:c1]))
            self.conns.setdefault(conn.cid, conn)
        return cpos, None


def _chunk_data(header: dict[str, bytes], data: memoryview, cut: bool) -> tuple[memoryview, bool]:
    """A chunk record's records, inflated within its declared ``size``; and whether they are cut short.

    ``cut``: the file ends inside this chunk record; an uncompressed chunk is
    then returned as far as it goes (its whole records are still messages).
    """
    comp = header.get("compression", b"none").decode("ascii", "replace")
    if comp not in _COMPRESSIONS:
        raise _Damage(f"chunk compression {comp!r} is not supported")
    declared = _u32(header, "size") if "size" in header else None
    if comp == "none":
        if declared is None or len(data) == declared:
            return data, False
        if cut and len(data) < declared:
            return data, True
        raise _Damage("chunk size differs from its header")
    try:
        return memoryview(inflate(comp, bytes(data), declared)), False
    except InflateError as err:
        raise _Damage(str(err)) from None


def _collect_connections(buf: memoryview, conns: dict[int, Connection]) -> None:
    """Find connection records (in the index, or inside chunks) without reading messages.

    Damage ends the search with what was found so far (a chunk cut by
    truncation still gives the connections before the cut); the message walk
    reports the damage itself.
    """
    if conns:
        return
    pos = len(MAGIC)
    try:
        _, _, _, pos = _record(buf, pos)
        while pos < len(buf):
            header, d0, d1, pos = _record(buf, pos, allow_short=True)
            op = _op(header)
            if op == OP_CONNECTION:
                conn = _connection(header, bytes(buf[d0:d1]))
                conns.setdefault(conn.cid, conn)
            elif op == OP_CHUNK:
                chunk, _short = _chunk_data(header, buf[d0:d1], cut=pos == len(buf))
                cpos = 0
                while cpos < len(chunk):
                    h, c0, c1, cpos = _record(chunk, cpos)
                    if _op(h) == OP_CONNECTION:
                        conn = _connection(h, bytes(chunk[c0:c1]))
                        conns.setdefault(conn.cid, conn)
    except (_Damage, OSError, ValueError, struct.error, EOFError, RuntimeError):
        return  # damage is reported by the message walk itself
