"""Scenario.from_dict: a log's recorded scenario back to the very Scenario that wrote it."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from uuvlab.sim import SCENARIOS, Scenario, ScenarioError


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_every_scenario_round_trips_through_json(name: str) -> None:
    sc = SCENARIOS[name]
    assert Scenario.from_dict(json.loads(json.dumps(sc.to_dict()))) == sc


def test_non_finite_values_and_options_round_trip() -> None:
    sc = replace(SCENARIOS["pool-calm"], seed=77, duration_s=12.5)
    sc = replace(sc, sonar=replace(sc.sonar, max_range_m=float("inf"), burst_probes=("bow_left",)))
    data = json.loads(json.dumps(sc.to_dict()))
    assert data["sonar"]["max_range_m"] == "inf"
    assert Scenario.from_dict(data) == sc


def test_unknown_or_broken_entries_are_named() -> None:
    data = SCENARIOS["pool-calm"].to_dict()
    with pytest.raises(ScenarioError, match="unknown keys: warp"):
        Scenario.from_dict({**data, "warp": 1})
    with pytest.raises(ScenarioError, match="unusable"):
        Scenario.from_dict({**data, "sonar": {"dead_probe": "periscope"}})
    with pytest.raises(ScenarioError, match="not a JSON object"):
        Scenario.from_dict([1, 2])  # a wrong type, as from a damaged log
