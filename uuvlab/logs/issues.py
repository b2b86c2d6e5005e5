"""LogIssue: a warning about a log that was still read (gaps, damage, lost signals)."""

from __future__ import annotations

from dataclasses import dataclass

#: what every verb says of a log with no message at all (``inspect``, ``score``, ``replay``, the dashboard)
NO_MESSAGES = "the log holds no messages"


@dataclass(frozen=True)
class LogIssue:
    """One finding about a log: a short code, a sentence, and the topic it concerns."""

    code: str
    message: str
    topic: str | None = None

    def __str__(self) -> str:
        where = f" [{self.topic}]" if self.topic else ""
        return f"{self.code}{where}: {self.message}"
