"""The raw layer under MissionLog: connections and undecoded messages in file order.

Every reader turns a file into a ``RawLog``: the connections (topic, type,
embedded definition, serialization) and an iterator of ``(connection id,
log_time_ns, data)`` in file order. Damage found mid-iteration becomes a
``LogIssue`` plus an early stop (a salvaged prefix) when something was read,
and a ``LogCorruptError`` when nothing was.
"""

from __future__ import annotations

import mmap
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

from ..errors import LogCorruptError
from ..issues import LogIssue

RawMessageTuple = tuple[int, int, bytes]


@dataclass(frozen=True)
class Connection:
    """One topic stream of a log as stored (a ROS 1 connection, rosbag2 topic, MCAP channel)."""

    cid: int
    topic: str
    msgtype: str
    #: embedded definition text ("" when the file carries none)
    msgdef: str = ""
    #: "msg", "idl" or "" (none)
    msgdef_format: str = ""
    #: "ros1", "cdr" or whatever the file claims
    serialization: str = "cdr"


@dataclass(frozen=True)
class RawMessage:
    """One undecoded message: channel/connection id, topic, type, log time and bytes."""

    cid: int
    topic: str
    msgtype: str
    log_time_ns: int
    data: bytes


@dataclass
class RawLog:
    """An opened log: its connections and a one-shot iterator over its messages.

    ``iterate`` yields (cid, log_time_ns, data) in file order; it may append to
    ``issues`` while it runs (salvage, messages of unknown connections).
    """

    path: Path
    format: str
    connections: dict[int, Connection]
    iterate: Callable[[], Iterator[RawMessageTuple]]
    issues: list[LogIssue] = field(default_factory=list)
    closers: list[Callable[[], None]] = field(default_factory=list)
    #: messages per topic the file's index or metadata promises (filled by
    #: readers, possibly only once iteration has finished: MCAP statistics)
    promised: dict[str, int] = field(default_factory=dict)
    #: the unit of a topic's thruster values where the reader knows it (``units.THRUST_UNITS``):
    #: an ArduPilot log's PWM outputs and the normalised commands derived from them
    units: dict[str, str] = field(default_factory=dict)

    def close(self) -> None:
        """Release files and temporary folders the reader holds."""
        while self.closers:
            self.closers.pop()()

    def raw_messages(self) -> Iterator[RawMessage]:
        """The messages with their topic and type (the API behind ``inspect`` and conformance)."""
        conns = self.connections
        for cid, t, data in self.iterate():
            c = conns.get(cid)
            yield RawMessage(cid, c.topic if c else "", c.msgtype if c else "", t, data)


def salvage(path: Path, issues: list[LogIssue], read: int, err: BaseException, where: str) -> None:
    """Record damage found after ``read`` messages; raise if nothing could be read."""
    name = type(err).__name__
    # A reader's own private damage class says nothing to a user; a codec's class name does.
    what = (str(err) if name.startswith("_") else f"{name}: {err}") if str(err) else name
    if read == 0:
        raise LogCorruptError(path, f"damaged {where}, no message could be read ({what})") from err
    issues.append(LogIssue("salvaged", f"file damaged {where}: kept the {read} messages before the damage ({what})"))


def map_file(f: BinaryIO) -> memoryview:
    """The whole file as a read-only memory map (no copy: pages are read as the walk reaches them).

    An empty file maps to an empty view (mmap refuses length 0). The map
    lives as long as a view of it does; the file object may be closed.
    """
    size = f.seek(0, 2)
    f.seek(0)
    if size == 0:
        return memoryview(b"")
    return memoryview(mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ))


def drop_pages(view: memoryview, start: int, end: int) -> None:
    """Tell the kernel the mapped bytes ``view[start:end]`` are done with (they leave this process's RSS).

    The walk reads a file front to back once: what it has passed is not
    needed again, and dropping it keeps the peak memory at the decoded
    tables plus what is being read, not the file's size. A no-op for a view
    that is no memory map.
    """
    obj = view.obj
    if not isinstance(obj, mmap.mmap):
        return
    lo = start - start % mmap.PAGESIZE
    hi = end - end % mmap.PAGESIZE
    if hi > lo:
        try:
            obj.madvise(mmap.MADV_DONTNEED, lo, hi - lo)
        except (OSError, ValueError):
            pass  # advice only
