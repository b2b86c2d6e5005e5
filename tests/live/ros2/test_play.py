"""``uuvlab play`` into a real ROS 2 graph: a log's inputs to uuvlab's node in lockstep (issue 24)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from tests.live.ros2.conftest import REPO_ROOT
from uuvlab.cli import main as cli_main

pytestmark = [pytest.mark.ros, pytest.mark.xdist_group("ros2")]

CASE_2 = REPO_ROOT / "datasets" / "paper" / "case-2.mcap"


def test_play_lockstep_gives_the_log_s_commands_and_records_them(
    uuv_msgs: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from uuvlab.logs import open_log
    from uuvlab.replay import replay

    out = tmp_path / "played"
    args = ["play", str(CASE_2), "--lockstep", "--with-node", "--end", "10", "--record", str(out), "--check"]
    assert cli_main(args) == 0
    line = capsys.readouterr().out
    assert "commands: 200 received, 200 of 200 identical to the log's: IDENTICAL" in line, line
    recorded = open_log(out)
    assert len(recorded.heading) == len(recorded.thrusters) == 200
    assert replay(recorded).verdict == "IDENTICAL"


def test_play_finds_the_first_divergence_of_another_node(
    uuv_msgs: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = json.loads(json.dumps(open_config()))
    config["pid"]["kp"] = 0.6
    cfg = tmp_path / "kp.json"
    cfg.write_text(json.dumps({"controller": config}), encoding="utf-8")
    args = ["play", str(CASE_2), "--lockstep", "--with-node", "--node-config", str(cfg), "--end", "5", "--check"]
    assert cli_main(args) == 1
    line = capsys.readouterr().out
    assert "DIVERGED (first divergence at stamp" in line, line


def open_config() -> dict[str, Any]:
    """case-2's recorded controller config, as a dict."""
    from uuvlab.logs import open_log

    config = open_log(CASE_2).controller_config()
    assert config is not None
    out: dict[str, Any] = config.to_dict()
    return out


def test_play_at_a_rate_with_a_topic_subset(
    uuv_msgs: dict[str, Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # No lockstep: paced on the wall clock, commands collected as they come; compass and
    # target only, so the node plans nothing. The node's compass subscription is best_effort:
    # a reading sent while its reader is still matching our writer may be lost, so only most
    # of the 40 commands are required here (lockstep is the deterministic mode).
    topics = "/compass/heading,/heading/target"
    args = ["play", str(CASE_2), "--rate", "4", "--end", "2", "--topics", topics, "--with-node"]
    assert cli_main(args) == 0
    line = capsys.readouterr().out
    assert "played 41 inputs (rate 4)" in line, line
    received = int(line.split("commands: ")[1].split(" received")[0])
    assert 30 <= received <= 40, line
