"""``uuvlab resim`` through the real command line (uuvlab.cli.main): rows, credibility, JSON, --out."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

import pytest

from uuvlab.cli import main
from uuvlab.logs import open_log
from uuvlab.logs.writers import write_log
from uuvlab.metrics import score_run
from uuvlab.onboard.topics import COMPASS_TOPIC
from uuvlab.replay import replay
from uuvlab.resim import resim

from .conftest import dataset_path, dataset_records

TABLE6 = ("max_abs_deviation_deg", "mean_deviation_deg", "std_deviation_deg", "passed")


def test_prints_credibility_then_three_rows_and_writes_json_and_the_whatif_log(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src = dataset_path("case-2.mcap")
    js, out = tmp_path / "r.json", tmp_path / "whatif.mcap"
    code = main(["resim", str(src), "--set", "pid.kp=0.8", "--json", str(js), "--out", str(out)])
    text = capsys.readouterr().out
    assert code == 0
    lines = text.splitlines()
    cred = next(i for i, line in enumerate(lines) if line.startswith("credibility: EXACT"))
    rows = {
        line.split()[0]: line.split()[1:]
        for line in lines
        if line.split()[:1] in (["recorded"], ["baseline"], ["what-if"])
    }
    assert set(rows) == {"recorded", "baseline", "what-if"}
    assert cred < min(i for i, line in enumerate(lines) if line.startswith("recorded "))
    expected = resim(open_log(src, cache=False), {"pid.kp": 0.8}).table6()
    for label, key in (("recorded", "recorded"), ("baseline", "baseline"), ("what-if", "whatif")):
        assert rows[label] == [
            f"{expected[key]['max_abs_deviation_deg']:.3f}",
            f"{expected[key]['mean_deviation_deg']:.3f}",
            f"{expected[key]['std_deviation_deg']:.3f}",
            "PASS" if expected[key]["passed"] else "FAIL",
        ]
    doc = json.loads(js.read_text())
    assert {"world", "credibility", "model", "table6"} <= set(doc)
    assert doc["credibility"]["verdict"] == "EXACT" and doc["model"] is None
    assert {k: set(v) for k, v in doc["table6"].items()} == {r: set(TABLE6) for r in ("recorded", "baseline", "whatif")}
    assert doc["table6"] == expected
    # the what-if log opens like any other: the same Table 6, and it replays IDENTICAL with its own config
    written = open_log(out, cache=False)
    figures = score_run(written).figures
    for key in TABLE6[:3]:
        assert math.isclose(figures[key], doc["table6"]["whatif"][key], rel_tol=0, abs_tol=1e-12)
    cfg = written.controller_config()
    assert cfg is not None and cfg.pid.kp == 0.8
    assert replay(written).verdict == "IDENTICAL"


def test_a_log_without_a_scenario_is_refused_in_one_line_for_world_scenario(
    copy_without_scenario: Callable[[str], Path], capsys: pytest.CaptureFixture[str]
) -> None:
    copy = copy_without_scenario("case-3")
    # the copy is the dataset with nothing else changed
    original, again = open_log(dataset_path("case-3"), cache=False), open_log(copy, cache=False)
    for name, table in original.tables.items():
        assert table.equals(again.tables[name]), name
    code = main(["resim", str(copy), "--world", "scenario"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "cannot re-simulate: no scenario in /uuvlab/config" in err and str(copy) in err


def test_a_log_without_compass_is_unusable_naming_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    records = [r for r in dataset_records("case-3") if r.topic != COMPASS_TOPIC]
    path = write_log(records, tmp_path / "no-compass.mcap", "mcap")
    code = main(["resim", str(path)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert "cannot re-simulate" in err and "compass" in err


def _exit_code(argv: list[str]) -> int:
    """main()'s status, or the parser's when it exits (argparse errors)."""
    try:
        return main(argv)
    except SystemExit as stop:
        return int(stop.code or 0)


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--set", "pid.nope=1"], "pid.nope"),
        (["--set", "kp"], "expected KEY=VALUE"),
        (["--world", "moon"], "invalid choice"),
    ],
)
def test_bad_requests_are_one_line_exit_2(extra: list[str], needle: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert _exit_code(["resim", str(dataset_path("case-3")), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err


def test_an_existing_out_is_refused_before_simulating(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "there.mcap"
    out.write_bytes(b"keep")
    assert main(["resim", str(dataset_path("case-3")), "--out", str(out)]) == 2
    assert "exists already" in capsys.readouterr().err and out.read_bytes() == b"keep"


def test_a_recording_flown_in_manual_is_refused_with_the_reason(capsys: pytest.CaptureFixture[str]) -> None:
    """small.BIN was flown in MANUAL: its Table 6 is NOT EVALUATED, so there is no baseline to judge a
    world by; resim refuses in one line (exit 2) instead of a verdict on numbers that judge nothing."""
    log = Path(__file__).resolve().parents[1] / "data" / "ardusub" / "small.BIN"
    assert main(["resim", str(log), "--set", "pid.kp=0.8"]) == 2
    got = capsys.readouterr()
    assert got.out == ""
    assert got.err.strip().endswith(
        "cannot re-simulate: the recording's Table 6 is NOT EVALUATED: no heading controller engaged anywhere "
        "in the log: MANUAL (the pilot's sticks go straight to the motors) 0.1-23.7 s"
    )
    assert len(got.err.strip().splitlines()) == 1
