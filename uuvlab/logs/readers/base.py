"""The raw layer under MissionLog: connections and undecoded messages in file order.

Every reader turns a file into a ``RawLog``: the connections (topic, type,
embedded definition, serialization) and an iterator of ``(connection id,
log_time_ns, data)`` in file order. Damage found mid-iteration becomes a
``LogIssue`` plus an early stop (a salvaged prefix) when something was read,
and a ``LogCorruptError`` when nothing was.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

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
