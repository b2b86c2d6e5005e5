"""Every committed sample log replays bit for bit with its recorded config."""

from __future__ import annotations

from pathlib import Path

import pytest

from uuvlab.logs import open_log
from uuvlab.replay import DIVERGED, IDENTICAL, replay

from .test_replay import _first_wrong_branch_stamp

DATASETS = Path(__file__).resolve().parents[2] / "datasets"
LOGS = sorted(p for p in DATASETS.glob("*/*") if p.name not in ("campaign.toml", "README.md"))


def test_there_are_datasets_in_every_format() -> None:
    suffixes = {p.suffix for p in LOGS}
    assert len(LOGS) >= 15
    assert {".bag", ".mcap", ""} <= suffixes  # ROS 1, MCAP, ROS 2 bag folders


@pytest.mark.parametrize("path", LOGS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_dataset_replays_identical(path: Path) -> None:
    log = open_log(path, cache=False)
    result = replay(log)
    assert result.config_source == "recorded"
    assert result.verdict == IDENTICAL, result.to_pandas().to_string()


def test_paper_rule_dataset_needs_the_paper_rule() -> None:
    log = open_log(DATASETS / "pool-campaign" / "11-paper-rule", cache=False)
    cfg = log.controller_config()
    assert cfg.planner.rule == "paper"
    geometric = replay(log, overrides={"planner.rule": "geometric"})
    assert geometric.verdict == DIVERGED
    expected = _first_wrong_branch_stamp(
        log.plan.sort_values("stamp_ns"), cfg.planner.probe_separation_m, cfg.planner.planning_distance_m
    )
    assert (geometric.first_divergence.table, geometric.first_divergence.stamp_ns) == ("plan", expected)
