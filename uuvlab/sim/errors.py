"""Errors of the simulator."""

from __future__ import annotations

from uuvlab.errors import UuvlabError


class ScenarioError(UuvlabError, ValueError):
    """A scenario that does not exist or cannot be run as asked."""
