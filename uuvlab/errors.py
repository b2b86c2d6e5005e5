"""uuvlab's exception tree (the root lives in ``uuvlab.onboard.errors``).

Every class builds a message that names the file or input and the problem;
third-party errors are wrapped at the boundary with ``raise ... from err``.
"""

from __future__ import annotations

from uuvlab.onboard.errors import ConfigError, EventError, UuvlabError

__all__ = ["ConfigError", "EventError", "UuvlabError", "UsageError"]


class UsageError(UuvlabError, ValueError):
    """A command-line request that cannot be carried out as asked."""
