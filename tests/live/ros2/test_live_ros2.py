"""``uuvlab live-test --ros 2`` on a real ROS 2 graph: recorded, opened, replayed IDENTICAL (issue 24)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pytest

from uuvlab.cli import main as cli_main

pytestmark = [pytest.mark.ros, pytest.mark.xdist_group("ros2")]

_OURS = ("uuvlab.live.ros2_vehicle", "uuvlab.live.ros2_recorder", "uuvlab.onboard.ros2_node")


def _left_running(out: Path) -> list[str]:
    """Processes of a run still alive: the run's nodes whose command line names its bag or config."""
    left = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode("utf-8", "replace")
        except OSError:
            continue
        if any(m in cmd for m in _OURS) and (str(out) in cmd or "uuvlab-live2-" in cmd):
            left.append(f"{pid}: {cmd}")
    return left


def _run(tmp_path: Path, name: str, *extra: str) -> tuple[int, dict[str, Any], Path]:
    out = tmp_path / name
    summary = tmp_path / f"{name}.json"
    args = ["live-test", "--ros", "2", "--scenario", "paper-case-1", "--out", str(out), "--check"]
    code = cli_main([*args, "--json", str(summary), *extra])
    return code, json.loads(summary.read_text(encoding="utf-8")), out


def test_live_ros2_records_a_rosbag2_that_replays_identical(uuv_msgs: dict[str, Any], tmp_path: Path) -> None:
    from rosbags.highlevel import AnyReader

    from uuvlab.logs import open_log

    code, summary, out = _run(tmp_path, "live2", "--duration", "20")
    assert code == 0, summary
    assert summary["replay"]["links"] == "IDENTICAL"
    assert summary["vehicle"]["commands_received"] == summary["replay"]["compass_readings"] == 401
    assert summary["vehicle"]["commands_missed"] == 0
    assert summary["exit_codes"] == {"recorder": 0, "heading node": 0, "vehicle node": 0}
    assert sorted(p.name for p in out.iterdir()) == ["live2.mcap", "metadata.yaml"]
    with AnyReader([out]) as reader:  # the ros2 bag layout, read by rosbags itself
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types["/thrusters/command"] == "uuv_msgs/msg/ThrusterCommand"
        v = summary["vehicle"]  # all it sent, and the plans, controls and commands, and the config
        assert reader.message_count == sum(v["published"].values()) + v["plans_received"] + 2 * 401 + 1
    log = open_log(out)
    assert len(log.heading) == 401
    assert _left_running(out) == []


def test_live_ros2_faults_replay_identical(uuv_msgs: dict[str, Any], tmp_path: Path) -> None:
    code, summary, out = _run(
        tmp_path,
        "faults2",
        "--duration",
        "18",
        "--probe-silence",
        "bow_left,stern_left@3:6",
        "--probe-silence",
        "bow_right,stern_right,bow_left@8:11",
        "--compass-silence",
        "13:15",
        "--command-timeout",
        "0.3",
    )
    assert code == 0, summary
    assert summary["replay"]["links"] == "IDENTICAL"
    vehicle = summary["vehicle"]
    assert vehicle["thrust_zeroed_s"] == [pytest.approx(13.25, abs=0.06)]  # the watchdog, 0.3 s into the silence
    assert vehicle["compass_silence_s"] == [13.0, 15.0]
    assert _left_running(out) == []


def test_live_ros2_refuses_an_existing_output(uuv_msgs: dict[str, Any], tmp_path: Path) -> None:
    (tmp_path / "there").mkdir()
    code = cli_main(
        ["live-test", "--ros", "2", "--scenario", "paper-case-1", "--duration", "1", "--out", str(tmp_path / "there")]
    )
    assert code == 2
