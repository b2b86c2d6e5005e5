"""Writing the vehicle's topic contract (DESIGN 4) to ROS 1, ROS 2 and MCAP logs.

``write_log(records, path, fmt)`` streams ``Record``s (uuvlab.logs.contract)
into one of ``FORMATS``:

========================  ==================================================
``"ros1"``                ROS 1 bag (.bag), chunk compression None/bz2/lz4
``"ros2-mcap"``           rosbag2 directory, mcap storage
``"ros2-sqlite3"``        rosbag2 directory, sqlite3 storage
``"mcap"``                plain MCAP file, ros2 profile (cdr)
``"mcap-ros1"``           plain MCAP file, ros1 profile
========================  ==================================================

Records are written in the order given with their log times (the recorder's
receive times); header stamps are the messages' own ``stamp_ns``. Readers
return messages by log time, so give them in non-decreasing log time, as a
recorder stores them, when the read order must be the given one (ROS 1
index-based readers return equal log times in connection order). The
uuv_msgs definitions are embedded in every format. The output appears only
when complete (see ``staging``); an existing path raises OutputExistsError,
bad records LogWriteError, and neither leaves anything behind.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from uuvlab.logs.contract import Record
from uuvlab.logs.errors import LogWriteError
from uuvlab.logs.writers import mcap_file, ros1, ros2
from uuvlab.logs.writers.staging import check_free, staged_output


class Writer(Protocol):
    """Writes records to ``staged`` (errors name ``path``, where the log will appear); returns the count."""

    def __call__(self, records: Iterable[Record], staged: Path, path: Path, compression: str | None, /) -> int:
        """Write every record, or raise LogWriteError."""
        ...


@dataclass(frozen=True)
class LogFormat:
    """One writable format: its writer and the compressions it offers (None: uncompressed)."""

    write: Writer
    compressions: tuple[str | None, ...]


def _ros2_mcap(records: Iterable[Record], staged: Path, path: Path, compression: str | None) -> int:
    return ros2.write_rosbag2(records, staged, path, "mcap", compression)


def _ros2_sqlite3(records: Iterable[Record], staged: Path, path: Path, compression: str | None) -> int:
    return ros2.write_rosbag2(records, staged, path, "sqlite3", compression)


def _mcap_ros2(records: Iterable[Record], staged: Path, path: Path, compression: str | None) -> int:
    return mcap_file.write_mcap(records, staged, path, "ros2", compression)


def _mcap_ros1(records: Iterable[Record], staged: Path, path: Path, compression: str | None) -> int:
    return mcap_file.write_mcap(records, staged, path, "ros1", compression)


#: Format name -> how it is written; the one place a format is registered.
WRITERS: dict[str, LogFormat] = {
    "ros1": LogFormat(ros1.write_ros1, ros1.COMPRESSIONS),
    "ros2-mcap": LogFormat(_ros2_mcap, ros2.COMPRESSIONS["mcap"]),
    "ros2-sqlite3": LogFormat(_ros2_sqlite3, ros2.COMPRESSIONS["sqlite3"]),
    "mcap": LogFormat(_mcap_ros2, mcap_file.COMPRESSIONS),
    "mcap-ros1": LogFormat(_mcap_ros1, mcap_file.COMPRESSIONS),
}

FORMATS: tuple[str, ...] = tuple(WRITERS)

#: The compressions each format accepts (None: uncompressed).
COMPRESSIONS: dict[str, tuple[str | None, ...]] = {name: f.compressions for name, f in WRITERS.items()}


def write_log(records: Iterable[Record], path: str | Path, fmt: str, *, compression: str | None = None) -> Path:
    """Write ``records`` to a new log at ``path`` in format ``fmt``; return the path.

    ``path`` is the bag file (ros1), the bag directory (ros2-*) or the MCAP
    file. ``compression`` must be one of ``COMPRESSIONS[fmt]``. Raises
    OutputExistsError if ``path`` exists, LogWriteError for an unknown format
    or compression, a record whose topic is not in the contract or whose
    values the format cannot hold, or a failing writer; in every error case
    nothing is left at ``path`` or beside it.
    """
    path = Path(path)
    chosen = WRITERS.get(fmt)
    if chosen is None:
        raise LogWriteError(path, f"unknown log format {fmt!r}; choose one of {', '.join(FORMATS)}")
    if compression not in chosen.compressions:
        offered = ", ".join(str(c) for c in chosen.compressions if c is not None)
        raise LogWriteError(path, f"format {fmt} offers compression {offered} (or none), not {compression!r}")
    check_free(path)
    with staged_output(path) as staged:
        chosen.write(records, staged, path, compression)
    return path


__all__ = ["COMPRESSIONS", "FORMATS", "WRITERS", "LogFormat", "Writer", "write_log"]
