"""``uuvlab inspect`` and ``uuvlab score`` on ArduSub logs, through the command line (issue 14)."""

from __future__ import annotations

import csv
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from pymavlink import DFReader

from .paths import DATA, REPO
from .test_ardupilot_files import heading_hold_bin, heading_hold_tlog

BIN = DATA / "ardusub" / "small.BIN"
TLOG = DATA / "ardusub" / "small.tlog"


def uuvlab(*argv: str) -> subprocess.CompletedProcess[str]:
    """``uuvlab ARGV`` in a child (the installed entry point's main)."""
    code = "import sys; from uuvlab.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, cwd=REPO, timeout=300)


def _rows(text: str) -> dict[str, int]:
    """The ``signals:`` block of inspect's report: table -> rows."""
    block = text.split("signals:\n", 1)[1].split("\n\n", 1)[0]
    return {ln.split()[0]: int(ln.split()[1]) for ln in block.splitlines()}


@pytest.mark.parametrize(
    "path,fmt,topics,rows",
    [
        (BIN, "dataflash", ("/ATT", "/RCOU", "/PARM", "/MODE"), {"heading": 237, "target": 237, "thrusters": 237}),
        (TLOG, "tlog", ("/ATTITUDE", "/SERVO_OUTPUT_RAW", "/HEARTBEAT"), {"heading": 5245, "target": 528}),
    ],
)
def test_inspect_shows_heading_target_thrusters(path: Path, fmt: str, topics: tuple[str, ...], rows: dict) -> None:
    done = uuvlab("inspect", str(path), "--no-cache")
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert f"format:    {fmt}" in out
    got = _rows(out)
    assert all(got[k] == v for k, v in rows.items()), got
    assert got["thrusters"] > 0
    for t in topics:
        assert f"\n  {t} " in out
    signal_map = out.split("signal map:", 1)[1]
    assert 'topic = "/compass/heading"' in signal_map and 'topic = "/thrusters/command"' in signal_map


def _score(tmp_path: Path, *logs: Path, window: str = "arrival") -> dict[str, dict[str, str]]:
    folder = tmp_path / "runs"
    folder.mkdir()
    for p in logs:
        shutil.copyfile(p, folder / p.name)
    out = tmp_path / "runs.csv"
    done = uuvlab(
        "score", str(folder), "--db", str(tmp_path / "r.duckdb"), "--csv", str(out), "--workers", "0", "--quiet",
        "--window", window, "--no-cache",
    )  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    with out.open() as f:
        return {r["run_key"]: r for r in csv.DictReader(f)}


def test_score_gives_table6_of_a_handmade_heading_hold(tmp_path: Path) -> None:
    """DesYaw 359, Yaw 359 +- 1 alternately (crossing north): e = +-1, so max 1, mean 0, std 1;
    the tlog's yaw -pi/2 +- 0.01 rad against nav_bearing -90: std 0.01 rad in degrees."""
    made = tmp_path / "made"
    made.mkdir()
    rows = _score(tmp_path, heading_hold_bin(made / "hold.BIN"), heading_hold_tlog(made / "hold.tlog"))
    b = rows["hold.BIN"]
    assert b["status"] == "ok" and b["passed"] == "True"
    assert (float(b["max_abs_deviation_deg"]), float(b["mean_deviation_deg"]), float(b["std_deviation_deg"])) == (
        pytest.approx(1.0),
        pytest.approx(0.0, abs=1e-9),
        pytest.approx(1.0),
    )
    t = rows["hold.tlog"]
    # yaw is a float32 in MAVLink: 1e-5 deg of rounding
    assert float(t["std_deviation_deg"]) == pytest.approx(math.degrees(0.01), abs=1e-4)
    assert float(t["max_abs_deviation_deg"]) == pytest.approx(math.degrees(0.01), abs=1e-4)


def test_score_of_the_real_dataflash_flown_in_manual_is_not_evaluated(tmp_path: Path) -> None:
    """small.BIN was flown in MANUAL from its first MODE record (pymavlink's reading says so): no
    heading controller, so Table 6 of its 237 ATT readings would judge nothing (issue 23)."""
    r = DFReader.DFReader_binary(str(BIN))
    modes = []
    while (m := r.recv_match(type="MODE")) is not None:
        modes.append(int(m.ModeNum))
    assert modes == [19]  # MANUAL
    row = _score(tmp_path, BIN, TLOG, window="whole")["small.BIN"]
    assert row["status"] == "not_evaluated" and row["passed"] == "" and row["evaluated"] == "False"
    assert row["not_evaluated_reason"].startswith("no heading controller engaged anywhere in the log: MANUAL")
    assert row["std_deviation_deg"] == row["max_abs_deviation_deg"] == ""
    assert int(row["heading_samples"]) == 237 and int(row["engaged_samples"]) == 0
