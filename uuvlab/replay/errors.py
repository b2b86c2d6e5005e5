"""Errors of the replay engine."""

from __future__ import annotations

from collections.abc import Sequence

from uuvlab.errors import UuvlabError


class ReplayError(UuvlabError):
    """A log that cannot be replayed; names the log and the missing inputs."""

    def __init__(self, log_name: str, missing: Sequence[str], detail: str = "") -> None:
        self.log_name = log_name
        self.missing = tuple(missing)
        what = " and ".join(self.missing)
        extra = f" ({detail})" if detail else ""
        super().__init__(f"{log_name}: cannot replay: no {what} in the log{extra}")
