"""Errors of the metrics layer: every message names the run (file) and the problem."""

from __future__ import annotations

from pathlib import Path

from uuvlab.errors import UuvlabError

PathLike = str | Path


class MetricsError(UuvlabError, ValueError):
    """A run that cannot be scored as asked (no target heading, no compass, ...)."""

    def __init__(self, path: PathLike | None, problem: str) -> None:
        self.path = None if path is None else Path(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}" if self.path is not None else problem)


class SettingsError(UuvlabError, ValueError):
    """A scoring setting (window, threshold, campaign.toml entry) is unknown or impossible."""

    def __init__(self, where: str, problem: str) -> None:
        self.where = where
        self.problem = problem
        super().__init__(f"{where}: {problem}")
