"""uuvlab's exception tree (the root lives in ``uuvlab.onboard.errors``).

Every class builds a message that names the file or input and the problem;
third-party errors are wrapped at the boundary with ``raise ... from err``.
"""

from __future__ import annotations

from uuvlab.onboard.errors import ConfigError, EventError, UuvlabError

__all__ = ["ConfigError", "EventError", "InputFileError", "OutputIsInputError", "UuvlabError", "UsageError"]


class UsageError(UuvlabError, ValueError):
    """A command-line request that cannot be carried out as asked."""


class InputFileError(UsageError):
    """A text input (a topic map, campaign.toml, check.toml, --config, --baseline) that is refused
    before it is parsed: not a regular file, too large, not UTF-8, or outside the folder it must be in."""

    def __init__(self, what: str, path: object, problem: str) -> None:
        self.what = what
        self.path = path
        self.problem = problem
        super().__init__(f"{what} {path}: {problem}")


class OutputIsInputError(UsageError):
    """An output path that would replace or change an input (a log, a file of a bag folder, the
    results database, a settings file): refused before any work, ``--force`` or not."""

    def __init__(self, flag: str, path: object, what: str) -> None:
        self.flag = flag
        self.path = path
        self.what = what
        super().__init__(f"{flag} {path}: {what}; an output never replaces an input (name another file)")
