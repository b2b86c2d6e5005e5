"""Errors of the log layer: every message names the file and the problem."""

from __future__ import annotations

from pathlib import Path

from uuvlab.errors import UuvlabError

PathLike = str | Path


class LogError(UuvlabError):
    """A log that cannot be read or written as asked."""

    def __init__(self, path: PathLike, problem: str) -> None:
        self.path = Path(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class LogFormatError(LogError, ValueError):
    """The file is not a log of a format uuvlab reads, or of the format it claims."""


class LogCorruptError(LogError):
    """The file is a log, but damaged where it was read."""


class OutputExistsError(LogError, FileExistsError):
    """An output path exists already; uuvlab never overwrites silently."""


class MissingTypeError(LogError):
    """A topic's message type has no definition: not in the file, the stock stores or msg_dirs."""

    def __init__(self, path: PathLike, topic: str, msgtype: str, problem: str = "") -> None:
        self.topic = topic
        self.msgtype = msgtype
        detail = f": {problem}" if problem else ""
        super().__init__(path, f"no definition of message type {msgtype!r} (topic {topic}){detail}")


class UnsafeArchiveError(LogFormatError):
    """A zip archive that would write outside its target or exceeds the limits."""


class TopicMapError(LogError, ValueError):
    """A topic map (TOML) that cannot be parsed or names something impossible."""


class LogWriteError(LogError, ValueError):
    """Records that cannot be written as asked: an unknown topic, a value the format cannot hold,
    or a failure of the underlying writer. Nothing is left at the output path."""
