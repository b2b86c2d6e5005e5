"""The readers by log kind: which function opens what ``detect`` found.

One table, filled here and nowhere else (as rosbags keys its readers by
storage plugin): a new format is a reader function returning a ``RawLog``
and one line in ``READERS``. A zip is not a kind of log but a container:
``opened`` unpacks it and looks up the kind inside; ``open_raw`` does it for any path
(``uuvlab.logs.open`` builds MissionLogs on top, ``uuvlab.logs.ardulog`` reads ArduPilot
parameters and events through it).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Protocol

from ..detect import DATAFLASH, MCAP, ROS1, ROS2_DIR, SQLITE, TLOG, ZIP, ZSTD, detect
from ..errors import LogError, LogFormatError, PathLike
from ..safezip import extracted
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


def in_archive(err: LogError, archive: Path, inner: Path) -> LogError:
    """``err`` naming the archive's member (``run.zip:bag/x.db3``) instead of the temporary file it was
    unpacked to, which is gone by the time the message is read; ``err`` itself when it names another path."""
    if err.path != inner and inner not in err.path.parents:
        return err
    member = Path(inner.name) / err.path.relative_to(inner)
    named = type(err).__new__(type(err))  # the same class (LogCorruptError stays one), not re-initialised
    named.__dict__.update(vars(err))
    named.path = Path(f"{archive}:{member.as_posix().removesuffix('/.')}")
    named.args = (f"{named.path}: {err.problem}",)
    return named


@contextmanager
def opened(p: Path, kind: str) -> Iterator[tuple[RawLog, str | None]]:
    """The RawLog of ``p`` of ``kind`` (a zip unpacked first) and the format to show (``zip:<format>``).

    The RawLog is closed (and a zip's folder removed) when the block ends.
    """
    if kind == ZIP:
        with extracted(p) as inner:
            try:
                raw = open_kind(inner, detect(inner))
                try:
                    yield raw, f"zip:{raw.format}"
                finally:
                    raw.close()
            except LogError as err:
                raise in_archive(err, p, inner) from None
        return
    raw = open_kind(p, kind)
    try:
        yield raw, None
    finally:
        raw.close()


@contextmanager
def open_raw(path: PathLike) -> Iterator[RawLog]:
    """The raw layer of any log (zip included): connections and undecoded messages in file order."""
    p = Path(path)
    with opened(p, detect(p)) as (raw, _):
        yield raw
