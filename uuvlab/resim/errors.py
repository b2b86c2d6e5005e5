"""Errors of the re-simulation."""

from __future__ import annotations

from uuvlab.errors import UuvlabError


class ResimError(UuvlabError):
    """A re-simulation that cannot be carried out as asked."""


class UnusableLogError(ResimError, ValueError):
    """A log that cannot be re-simulated; names the log and what is missing."""

    def __init__(self, log_name: str, missing: str) -> None:
        self.log_name = log_name
        self.missing = missing
        super().__init__(f"{log_name}: cannot re-simulate: {missing}")
