"""ROS 2 bags (a rosbag2 directory, mcap or sqlite3 storage) through rosbags.

rosbags 0.11.9 writes metadata version 9 (the Jazzy layout: QoS profiles as
a YAML list, ``type_description_hash`` per topic). Both storages keep the
message definitions: the mcap storage as ``ros2msg`` schema records, the
sqlite3 storage in its ``message_definitions`` table (schema version 4, as
rosbag2 since Iron). Every topic also carries its RIHS01 type hash, which
rosbags' AnyReader checks against the stored definition. Latched topics
offer a transient_local QoS (depth 1), the others volatile (depth 10).

rosbags' mcap storage leaves every CRC 0 (no checksum); uuvlab fills in the
chunk, data-section and summary CRCs once the storage file is complete and
before rosbags compresses it whole (``zstd-file``), so a damaged byte in a
bag uuvlab wrote is found by any MCAP reader that checks CRCs.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import zstandard
from rosbags.interfaces import (
    Connection,
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer, WriterError
from rosbags.rosbag2.storage_mcap import McapWriter

from uuvlab.logs.contract import LATCHED_TOPICS
from uuvlab.logs.errors import LogWriteError
from uuvlab.logs.types import typestore
from uuvlab.logs.writers.convert import Encoder

if TYPE_CHECKING:
    from rosbags.rosbag2.writer import StorageWriter  # a Protocol rosbags defines for type checking only

#: rosbag2 metadata version written (rosbags supports 8 and 9).
METADATA_VERSION: Literal[8, 9] = 9

#: Compression name -> rosbag2 compression mode. "zstd-file" compresses the
#: storage file whole (the reader must unpack it first), "zstd-message" each
#: message's bytes; "zstd" (mcap storage only) compresses the MCAP chunks, so
#: the bag stays a plain, seekable MCAP file.
_MODES: dict[str, CompressionMode] = {
    "zstd": CompressionMode.STORAGE,
    "zstd-file": CompressionMode.FILE,
    "zstd-message": CompressionMode.MESSAGE,
}

#: Compressions each storage offers (None: uncompressed).
COMPRESSIONS: dict[str, tuple[str | None, ...]] = {
    "mcap": (None, "zstd", "zstd-file", "zstd-message"),
    "sqlite3": (None, "zstd-file", "zstd-message"),
}

_NO_TIME = QosTime(0, 0)  # rmw's "unspecified": the defaults (infinite)


def offered_qos(topic: str) -> Qos:
    """The QoS a publisher of ``topic`` offers: transient_local for latched topics."""
    latched = topic in LATCHED_TOPICS
    return Qos(
        history=QosHistory.KEEP_LAST,
        depth=1 if latched else 10,
        reliability=QosReliability.RELIABLE,
        durability=QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
        deadline=_NO_TIME,
        lifespan=_NO_TIME,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=_NO_TIME,
        avoid_ros_namespace_conventions=False,
    )


_REC = struct.Struct("<BQ")
_OP_CHUNK, _OP_DATA_END, _OP_FOOTER = 0x06, 0x0F, 0x02


def fill_crcs(path: Path) -> None:
    """Write the real chunk, data-section and summary CRCs into the MCAP file ``path`` (in place).

    For a file whose CRCs are 0 (rosbags' mcap storage); the records and
    their lengths stay as they are, only the CRC fields change.
    """
    buf = bytearray(path.read_bytes())
    view = memoryview(buf)
    pos = 8
    while pos + 9 <= len(buf):
        op, length = _REC.unpack_from(buf, pos)
        body = pos + 9
        if op == _OP_CHUNK:
            size = struct.unpack_from("<Q", buf, body + 16)[0]
            (klen,) = struct.unpack_from("<I", buf, body + 28)
            kind = bytes(buf[body + 32 : body + 32 + klen]).decode()
            (rlen,) = struct.unpack_from("<Q", buf, body + 32 + klen)
            records = view[body + 40 + klen : body + 40 + klen + rlen]
            plain = zstandard.ZstdDecompressor().decompress(records, max_output_size=size) if kind else records
            struct.pack_into("<I", buf, body + 24, zlib.crc32(plain))
        elif op == _OP_DATA_END:
            struct.pack_into("<I", buf, body, zlib.crc32(view[:pos]))
        elif op == _OP_FOOTER:
            (start,) = struct.unpack_from("<Q", buf, body)
            if start:
                struct.pack_into("<I", buf, body + 16, zlib.crc32(view[start : body + 16]))
            break
        pos = body + length
    view.release()
    path.write_bytes(buf)


class _CrcMcapWriter(McapWriter):
    """rosbags' mcap storage, with the CRCs filled in when the file is complete."""

    def close(self, version: int, metadata: str) -> None:
        """Finish the file (rosbags), then write its CRCs."""
        super().close(version, metadata)
        fill_crcs(self.path)


class _Writer(Writer):
    """rosbags' Writer with the mcap storage that writes CRCs."""

    STORAGE_PLUGINS: Mapping[StoragePlugin, type[StorageWriter]] = {
        **Writer.STORAGE_PLUGINS,
        StoragePlugin.MCAP: _CrcMcapWriter,
    }


def write_rosbag2(records: Iterable[object], staged: Path, path: Path, storage: str, compression: str | None) -> int:
    """Write ``records`` as a rosbag2 directory at ``staged`` with ``storage`` ("mcap" or "sqlite3").

    Errors name ``path``. Returns the message count.
    """
    store = typestore("ros2")
    encoder = Encoder(store, "ros2", path)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    try:
        writer = _Writer(staged, version=METADATA_VERSION, storage_plugin=plugin)
        if compression is not None:
            writer.set_compression(_MODES[compression], CompressionFormat.ZSTD)
        writer.open()
    except (WriterError, OSError) as err:
        raise LogWriteError(path, f"cannot start the ROS 2 bag: {err}") from err
    connections: dict[str, Connection] = {}
    count = 0
    try:
        for index, record in enumerate(records):
            enc = encoder.encode(index, record)
            conn = connections.get(enc.topic)
            if conn is None:
                conn = writer.add_connection(
                    enc.topic, enc.msgtype, typestore=store, offered_qos_profiles=[offered_qos(enc.topic)]
                )
                connections[enc.topic] = conn
            writer.write(conn, enc.log_time_ns, enc.data)
            count += 1
        writer.close()
    except BaseException as err:
        writer.abort()
        if isinstance(err, (WriterError, OSError)):
            raise LogWriteError(path, f"writing the ROS 2 bag failed: {err}") from err
        raise
    return count
