"""``uuvlab simulate``: the list, a written log other tools read, and one-line errors."""

from __future__ import annotations

from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

from uuvlab.cli import main
from uuvlab.logs.contract import TOPIC_TYPES
from uuvlab.logs.types import typestore
from uuvlab.sim import SCENARIOS


def test_list_prints_one_line_per_scenario(capsys: pytest.CaptureFixture) -> None:
    assert main(["simulate", "--list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == list(SCENARIOS)
    for required in (
        "paper-case-1",
        "paper-case-2",
        "paper-case-3",
        "tunnel-bend",
        "pool-dead-probe",
        "pool-dropout-burst",
        "pool-compass-bias",
        "pool-uncompensated-temperature",
        "pool-cross-current",
        "pool-paper-rule",
        "pool-recorder-jitter",
    ):
        assert required in SCENARIOS


@pytest.mark.parametrize("fmt", ["ros1", "mcap"])
def test_simulate_writes_a_log_rosbags_decodes(fmt: str, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / ("run.bag" if fmt == "ros1" else "run.mcap")
    assert (
        main(
            [
                "simulate",
                "--scenario",
                "pool-dead-probe",
                "--format",
                fmt,
                "--out",
                str(out),
                "--duration",
                "3",
                "--seed",
                "5",
            ]
        )
        == 0
    )
    assert str(out) in capsys.readouterr().out
    store = typestore("ros2")
    with AnyReader([out], default_typestore=store) as reader:
        topics = {c.topic for c in reader.connections}
        count = 0
        for conn, _t, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            count += 1
    # Everything of the contract but the dead probe's topic.
    assert topics == set(TOPIC_TYPES) - {"/sonar/stern_left"}
    assert count > 100


def test_unknown_scenario_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "x.mcap"
    assert main(["simulate", "--scenario", "no-such", "--format", "mcap", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown scenario 'no-such'" in err and "Traceback" not in err
    assert not out.exists()


def test_existing_output_is_never_overwritten(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "taken.bag"
    out.write_bytes(b"precious")
    assert main(["simulate", "--scenario", "paper-case-1", "--format", "ros1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "exists" in err and str(out) in err
    assert out.read_bytes() == b"precious"


def test_bad_options_are_one_line_errors(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "y.mcap"
    assert (
        main(["simulate", "--scenario", "pool-calm", "--format", "mcap", "--out", str(out), "--compass-rate", "5"]) == 2
    )
    assert "compass rate must be 10-50 Hz" in capsys.readouterr().err
    assert main(["simulate", "--scenario", "pool-calm", "--format", "mcap", "--out", str(out), "--duration", "-1"]) == 2
    assert "duration" in capsys.readouterr().err
    assert main(["simulate", "--scenario", "pool-calm"]) == 2
    assert "--list" in capsys.readouterr().err
    assert not out.exists()
