"""The readers by log kind: which function opens what ``detect`` found.

One table, filled here and nowhere else (as rosbags keys its readers by
storage plugin): a new format is a reader function returning a ``RawLog``
and one line in ``READERS``. A zip is not a kind of log but a container:
``uuvlab.logs.open`` unpacks it and looks up the kind inside.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

from ..detect import DATAFLASH, MCAP, ROS1, ROS2_DIR, SQLITE, TLOG, ZSTD
from ..errors import LogFormatError
from .base import RawLog
from .dataflash import open_dataflash
from .mcap import open_mcap
from .ros1 import open_ros1
from .rosbag2 import open_rosbag2
from .tlog import open_tlog


class Reader(Protocol):
    """Opens a log file or folder of one kind; the messages are read when the RawLog is iterated."""

    def __call__(self, path: Path, /) -> RawLog:
        """The log's connections and a one-shot iterator over its messages."""
        ...


#: ``detect`` kind -> its reader.
READERS: dict[str, Reader] = {
    ROS1: open_ros1,
    MCAP: open_mcap,
    SQLITE: open_rosbag2,
    ZSTD: open_rosbag2,
    ROS2_DIR: open_rosbag2,
    DATAFLASH: open_dataflash,
    TLOG: open_tlog,
}


def open_kind(path: Path, kind: str) -> RawLog:
    """Open ``path`` with the reader of ``kind``; a kind without one is a LogFormatError."""
    reader = READERS.get(kind)
    if reader is None:
        raise LogFormatError(path, f"cannot be opened as {kind}")
    return reader(path)
