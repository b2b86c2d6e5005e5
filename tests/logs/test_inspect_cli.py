"""``uuvlab inspect``: what it prints for a log, and a one-line error with exit 2 for bad input."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from uuvlab.cli import main
from uuvlab.logs.writers import write_log
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario

REPO = Path(__file__).resolve().parents[2]


def test_inspect_prints_format_topics_map_and_issues(tmp_path, capsys):
    run = simulate(get_scenario("pool-case-1"), seed=1, duration_s=2.0)
    bag = write_log(run.records, tmp_path / "run.bag", "ros1")
    assert main(["inspect", str(bag), "--no-cache"]) == 0
    out = capsys.readouterr().out
    assert "format:    ros1" in out
    n_compass = sum(1 for r in run.records if r.topic == "/compass/heading")
    line = next(x for x in out.splitlines() if x.strip().startswith("/compass/heading"))
    assert "uuv_msgs/msg/Heading" in line and f" {n_compass} " in line and "Hz" in line
    assert '[heading]\n  topic = "/compass/heading"' in out
    assert "issues: none" in out


def test_inspect_shows_guesses_and_missing_signals(tmp_path, capsys):
    bag = REPO / "tests" / "data" / "public" / "test.bag"
    assert main(["inspect", str(bag), "--no-cache"]) == 0
    out = capsys.readouterr().out
    assert "# missing: plan" in out and "signal-missing" in out


def test_unreadable_input_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "x.bag"
    bad.write_text("hello\n")
    proc = subprocess.run(
        [sys.executable, "-m", "uuvlab.cli", "inspect", str(bad)], capture_output=True, text=True, cwd=REPO, timeout=120
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "x.bag" in lines[0] and "Traceback" not in proc.stderr
