"""``uuvlab replay`` as a CI step: exit codes, JSON, messages."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from uuvlab.cli import main


def test_identical_exits_0_and_writes_json(make_log, tmp_path: Path, capsys) -> None:
    log = make_log("pool-case-1", "ros1")
    out = tmp_path / "result.json"
    assert main(["replay", str(log), "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "verdict: IDENTICAL" in text and "control.yaw_moment_nm" in text
    data = json.loads(out.read_text())
    assert data["verdict"] == "IDENTICAL" and data["order"] == "links"


def test_what_if_exits_1(make_log, capsys) -> None:
    log = make_log("pool-case-1", "ros1")
    assert main(["replay", str(log), "--set", "pid.kp=0.6", "--set", "planner.rule=paper"]) == 1
    text = capsys.readouterr().out
    assert "verdict: DIVERGED" in text and "first divergence:" in text


def test_tolerance_flag(make_log, capsys) -> None:
    log = make_log("pool-case-1", "ros1")
    assert main(["replay", str(log), "--set", "pid.kp=0.530000000001", "--tolerance", "1e-6"]) == 0
    assert "WITHIN_TOLERANCE" in capsys.readouterr().out


def test_config_file(make_log, tmp_path: Path, capsys) -> None:
    log = make_log("pool-case-1", "ros1")
    cfg = tmp_path / "c.toml"
    cfg.write_text("[pid]\nkp = 0.9\n")
    assert main(["replay", str(log), "--config", str(cfg)]) == 1
    bad = tmp_path / "bad.json"
    bad.write_text('{"pid": {"kp": "high"}}')
    assert main(["replay", str(log), "--config", str(bad)]) == 2
    assert "pid.kp" in capsys.readouterr().err


@pytest.mark.parametrize("args", [["--set", "pid.kz=1"], ["--set", "nonsense"], ["--tolerance", "abc"]])
def test_bad_arguments_exit_2_with_one_line(make_log, capsys, args) -> None:
    log = make_log("pool-case-1", "ros1")
    assert main(["replay", str(log), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("uuvlab replay: error:") and "\n" not in err


def test_unusable_log_exits_2_without_traceback(tmp_path: Path) -> None:
    junk = tmp_path / "junk.bag"
    junk.write_text("this is not a bag\n")
    proc = subprocess.run([sys.executable, "-m", "uuvlab.cli", "replay", str(junk)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and str(junk) in proc.stderr
