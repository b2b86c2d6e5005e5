"""MCAP files (ros1 and ros2 profiles; also rosbag2's mcap storage), read as a stream.

Records are read in file order with ``mcap.stream_reader.StreamReader``, so a
file without summary or index still reads, and a truncated file yields the
messages before the damage (the summary's Statistics, when they arrive, say
how many messages each channel should hold).
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import BinaryIO, Dict, Iterator, Optional

from mcap.exceptions import McapError
from mcap.records import Channel, Header, Message, Schema, Statistics
from mcap.reader import SeekingReader
from mcap.stream_reader import CRCValidationError, StreamReader
from rosbags.typesys.msg import normalize_msgtype

from ..errors import LogFormatError
from ..issues import LogIssue
from .base import Connection, RawLog, RawMessageTuple, salvage

_MAX_NS = 2**63 - 1
_SCHEMA_FORMATS = {"ros1msg": "msg", "ros2msg": "msg", "ros2idl": "idl"}
# What the mcap package (and the zstd/lz4 codecs under it) raise on damaged input.
_DAMAGE = (McapError, CRCValidationError, struct.error, EOFError, ValueError, KeyError, IndexError,
           UnicodeDecodeError, OSError, RuntimeError, MemoryError, OverflowError, AssertionError)
try:  # zstandard's error type is not an OSError/ValueError
    import zstandard

    _DAMAGE = _DAMAGE + (zstandard.ZstdError,)
except ImportError:  # pragma: no cover
    pass


def _connection(channel: Channel, schemas: Dict[int, Schema]) -> Connection:
    schema = schemas.get(channel.schema_id)
    if schema is None:
        return Connection(channel.id, channel.topic, "", "", "", channel.message_encoding)
    fmt = _SCHEMA_FORMATS.get(schema.encoding, "")
    text = schema.data.decode("utf-8", "replace") if fmt else ""
    return Connection(channel.id, channel.topic, normalize_msgtype(schema.name) if schema.name else "",
                      text, fmt, channel.message_encoding)


def open_mcap(path: Path, fmt: Optional[str] = None, *, source: Optional[Path] = None) -> RawLog:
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
        schemas: Dict[int, Schema] = {}
        conns = raw.connections
        read = 0
        f.seek(0)
        reader = StreamReader(f, validate_crcs=True, record_size_limit=1 << 30)
        try:
            for rec in reader.records:
                if isinstance(rec, Message):
                    if rec.log_time > _MAX_NS:
                        raise ValueError(f"message log time {rec.log_time} ns is past year 2262 (not int64)")
                    read += 1
                    yield rec.channel_id, rec.log_time, rec.data
                elif isinstance(rec, Channel):
                    if rec.id not in conns:
                        conns[rec.id] = _connection(rec, schemas)
                elif isinstance(rec, Schema):
                    schemas.setdefault(rec.id, rec)
                elif isinstance(rec, Statistics):
                    promised: Dict[str, int] = {}
                    for cid, n in rec.channel_message_counts.items():
                        c = conns.get(cid)
                        if c is not None:
                            promised[c.topic] = promised.get(c.topic, 0) + n
                    raw.promised.update(promised)
        except _DAMAGE as err:
            salvage(shown, raw.issues, read, err, f"at byte {f.tell()}")

    raw.iterate = iterate
    return raw


def _prescan(f: BinaryIO, raw: RawLog) -> None:
    """Know every channel before the messages: from the summary, else from a pass over the records.

    The topic map is chosen from the full topic list, so it must be known
    before the first message is decoded.
    """
    schemas: Dict[int, Schema] = {}
    channels: Dict[int, Channel] = {}
    try:
        summary = SeekingReader(f).get_summary()
    except _DAMAGE:
        summary = None
    if summary is not None and summary.channels:
        schemas, channels = dict(summary.schemas), dict(summary.channels)
    else:
        f.seek(0)
        try:
            for rec in StreamReader(f, record_size_limit=1 << 30).records:
                if isinstance(rec, Schema):
                    schemas.setdefault(rec.id, rec)
                elif isinstance(rec, Channel):
                    channels.setdefault(rec.id, rec)
        except _DAMAGE:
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
            raw.issues.append(LogIssue("profile", f"MCAP profile {first.profile!r} is not ros1/ros2: decoding by channel encoding"))
