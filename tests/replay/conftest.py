"""Logs for the replay tests: simulated runs written by the real writers."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from uuvlab.logs import open_log
from uuvlab.logs.writers import write_log
from uuvlab.sim.runner import SimRun, simulate
from uuvlab.sim.scenarios import get_scenario

_RUNS: dict[tuple[str, float], SimRun] = {}


def sim_run(scenario: str, duration_s: float) -> SimRun:
    key = (scenario, duration_s)
    if key not in _RUNS:
        _RUNS[key] = simulate(get_scenario(scenario), duration_s=duration_s)
    return _RUNS[key]


@pytest.fixture(scope="session")
def make_log(tmp_path_factory: pytest.TempPathFactory) -> Callable[..., Path]:
    """make_log(scenario, fmt, duration_s) -> path of a written log (cached per session)."""
    root = tmp_path_factory.mktemp("replay-logs")
    made: dict[tuple[str, str, float], Path] = {}

    def make(scenario: str, fmt: str = "mcap", duration_s: float = 30.0) -> Path:
        key = (scenario, fmt, duration_s)
        if key not in made:
            made[key] = write_log(sim_run(scenario, duration_s).records, root / f"{scenario}-{duration_s:g}.{fmt}", fmt)
        return made[key]

    return make


@pytest.fixture(scope="session")
def open_sim(make_log):
    """open_sim(scenario, fmt, duration_s) -> MissionLog."""

    def op(scenario: str, fmt: str = "mcap", duration_s: float = 30.0):
        return open_log(make_log(scenario, fmt, duration_s), cache=False)

    return op
