"""Errors of the report: a report that cannot be written (or printed) as asked."""

from __future__ import annotations

from pathlib import Path

from uuvlab.errors import UuvlabError


class ReportError(UuvlabError):
    """A report cannot be built, written or printed: names the file and the problem."""

    def __init__(self, path: str | Path, problem: str) -> None:
        self.path = Path(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")
