"""Plain MCAP files (no rosbag2 directory) written with the ``mcap`` package.

Two profiles, as the MCAP registry defines them:

- ``ros2``: ``ros2msg`` schemas (the definition with its dependencies,
  rosbag2's layout), ``cdr`` messages, channel metadata
  ``offered_qos_profiles`` (YAML, transient_local for latched topics) as the
  rosbag2 mcap storage writes it;
- ``ros1``: ``ros1msg`` schemas (the full text a ROS 1 connection header
  carries), ``ros1`` messages, channel metadata ``latching`` ("1"/"0") and
  ``md5sum``.

Files are chunked (1 MiB), with chunk, data-section and summary CRCs, a
summary (schemas, channels, statistics, chunk indexes) and summary offsets.
Publish time is set to the log time (the MCAP rule when it is not known);
``sequence`` counts messages per channel.
"""

from __future__ import annotations

from collections.abc import Iterable
from io import StringIO
from pathlib import Path

from mcap.exceptions import McapError
from mcap.writer import CompressionType, Writer
from rosbags.rosbag2.metadata import dump_qos_v9
from ruamel.yaml import YAML

from uuvlab.logs.contract import LATCHED_TOPICS
from uuvlab.logs.errors import LogWriteError
from uuvlab.logs.types import Flavour, ros1_name, typestore
from uuvlab.logs.writers.convert import Encoder
from uuvlab.logs.writers.ros2 import offered_qos
from uuvlab.onboard import __version__

#: Chunk compressions (None: uncompressed chunks).
COMPRESSIONS: tuple[str | None, ...] = (None, "zstd", "lz4")

_COMPRESSION = {None: CompressionType.NONE, "zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4}
_ENCODINGS = {"ros1": ("ros1msg", "ros1"), "ros2": ("ros2msg", "cdr")}


def qos_yaml(topic: str) -> str:
    """``offered_qos_profiles`` channel metadata of ``topic``, as rosbag2's mcap storage writes it."""
    stream = StringIO()
    yaml = YAML(typ="safe")
    yaml.default_flow_style = False
    yaml.dump(dump_qos_v9([offered_qos(topic)]), stream)
    return stream.getvalue().strip()


def write_mcap(records: Iterable[object], staged: Path, path: Path, flavour: Flavour, compression: str | None) -> int:
    """Write ``records`` as a plain MCAP file at ``staged`` with the ``flavour`` profile.

    Errors name ``path``. Returns the message count.
    """
    store = typestore(flavour)
    encoder = Encoder(store, flavour, path)
    schema_encoding, message_encoding = _ENCODINGS[flavour]
    ros_version = 1 if flavour == "ros1" else 2
    schemas: dict[str, int] = {}
    channels: dict[str, int] = {}
    sequences: dict[int, int] = {}
    count = 0
    try:
        with staged.open("xb") as stream:
            writer = Writer(
                stream,
                compression=_COMPRESSION[compression],
                enable_crcs=True,
                enable_data_crcs=True,
            )
            writer.start(profile=flavour, library=f"uuvlab {__version__}")
            for index, record in enumerate(records):
                enc = encoder.encode(index, record)
                channel_id = channels.get(enc.topic)
                if channel_id is None:
                    msgdef, md5sum = store.generate_msgdef(enc.msgtype, ros_version=ros_version)
                    name = ros1_name(enc.msgtype) if flavour == "ros1" else enc.msgtype
                    schema_id = schemas.get(name)
                    if schema_id is None:
                        schema_id = writer.register_schema(name, schema_encoding, msgdef.encode())
                        schemas[name] = schema_id
                    if flavour == "ros1":
                        metadata = {"latching": "1" if enc.topic in LATCHED_TOPICS else "0", "md5sum": md5sum}
                    else:
                        metadata = {"offered_qos_profiles": qos_yaml(enc.topic)}
                    channel_id = writer.register_channel(enc.topic, message_encoding, schema_id, metadata)
                    channels[enc.topic] = channel_id
                sequence = sequences.get(channel_id, 0)
                sequences[channel_id] = sequence + 1
                writer.add_message(channel_id, enc.log_time_ns, enc.data, enc.log_time_ns, sequence)
                count += 1
            writer.finish()  # type: ignore[no-untyped-call]  # mcap's Writer.finish has no annotations
    except (McapError, OSError) as err:
        raise LogWriteError(path, f"writing the MCAP file failed: {err}") from err
    return count
