"""Errors of the campaign machinery: the results store."""

from __future__ import annotations

from pathlib import Path

from uuvlab.errors import UuvlabError
from uuvlab.metrics.errors import PathLike


class StoreError(UuvlabError):
    """The results database cannot be opened, read or written."""

    def __init__(self, path: PathLike, problem: str) -> None:
        self.path = Path(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class WorkerError(UuvlabError):
    """A Dask worker died on a run (killed, out of memory): recorded as the run's error."""
