"""The root of uuvlab's exception tree.

It lives in the onboard package because the onboard package imports nothing
else of uuvlab, while everything else of uuvlab may import it.
"""

from __future__ import annotations


class UuvlabError(Exception):
    """Root of every error uuvlab raises on purpose."""


class ConfigError(UuvlabError, ValueError):
    """A configuration value is unknown, of the wrong type or impossible."""

    def __init__(self, key: str, problem: str) -> None:
        self.key = key
        self.problem = problem
        super().__init__(f"config key {key!r}: {problem}")

    def under(self, prefix: str) -> "ConfigError":
        """Return the same error with its key placed under ``prefix``."""
        return ConfigError(f"{prefix}.{self.key}", self.problem)


class EventError(UuvlabError, ValueError):
    """An event handed to the controller cannot be interpreted."""
