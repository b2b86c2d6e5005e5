"""ROS 1 bags (format 2.0) through rosbags' rosbag1 writer.

Each connection header carries the full message definition (the type and
every type it uses, as ``rosbag record`` stores it) and its md5sum, so any
ROS 1 tool decodes the uuv_msgs types without having them installed.
Latched topics get ``latching=1``, others ``latching=0``, as a rospy
publisher announces them.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import lz4.frame as lz4_frame
from rosbags.interfaces import Connection
from rosbags.rosbag1 import Writer, WriterError

from uuvlab.logs.contract import LATCHED_TOPICS
from uuvlab.logs.errors import LogWriteError
from uuvlab.logs.types import typestore
from uuvlab.logs.writers.convert import Encoder

#: Chunk compressions a ROS 1 bag offers (None: uncompressed chunks).
COMPRESSIONS = (None, "bz2", "lz4")


def ros_lz4(data: bytes) -> bytes:
    """An LZ4 frame that ROS 1's own roslz4 decodes.

    roslz4 (rosbag.Bag, rosbag play) accepts only frames with a content
    checksum, no content-size field and independent blocks (what roslz4
    itself writes); rosbags 0.11.9 writes the python-lz4 defaults (no
    checksum, size stored, linked blocks), which roslz4 rejects as
    "malformed data to decompress". rosbags reads both kinds.
    """
    frame: bytes = lz4_frame.compress(
        data,
        compression_level=0,
        content_checksum=True,
        store_size=False,
        block_linked=False,
        block_size=lz4_frame.BLOCKSIZE_MAX1MB,
    )
    return frame


def write_ros1(records: Iterable[object], staged: Path, path: Path, compression: str | None) -> int:
    """Write ``records`` as a ROS 1 bag at ``staged``; errors name ``path``. Returns the message count."""
    store = typestore("ros1")
    encoder = Encoder(store, "ros1", path)
    try:
        writer = Writer(staged)
        if compression is not None:
            writer.set_compression(Writer.CompressionFormat[compression.upper()])
            if compression == "lz4":
                writer.compressor = ros_lz4
        writer.open()
    except (WriterError, OSError) as err:
        raise LogWriteError(path, f"cannot start the ROS 1 bag: {err}") from err
    connections: dict[str, Connection] = {}
    count = 0
    try:
        for index, record in enumerate(records):
            enc = encoder.encode(index, record)
            conn = connections.get(enc.topic)
            if conn is None:
                conn = writer.add_connection(
                    enc.topic,
                    enc.msgtype,
                    typestore=store,
                    latching=1 if enc.topic in LATCHED_TOPICS else 0,
                )
                connections[enc.topic] = conn
            writer.write(conn, enc.log_time_ns, enc.data)
            count += 1
        writer.close()
    except (WriterError, OSError) as err:
        raise LogWriteError(path, f"writing the ROS 1 bag failed: {err}") from err
    finally:
        # rosbag1.Writer has no abort(): release the file so the staged copy can be removed.
        if writer.bio is not None and not writer.bio.closed:
            writer.bio.close()
    return count
