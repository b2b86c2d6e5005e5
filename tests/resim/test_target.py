"""``uuvlab resim --target-deg``: a log that records no target is re-simulated against the one given.

The copy is the paper's case 2 with its one /heading/target message left out (written by
the real writer, nothing else changed): given the recorded target (325 deg), every row of
Table 6 is the original log's; given another, the recorded row moves (the recording did
not change, only what it is scored against). The simulated runs of a recorded scenario
keep the scenario's own target (the world is the recorded one, its operator included);
a reconstructed world (world="log") takes the given target from the log's target table.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from uuvlab.cli import main
from uuvlab.logs.writers import write_log
from uuvlab.onboard.topics import TARGET_TOPIC

from .conftest import dataset_path, dataset_records

ROWS = ("recorded", "baseline", "whatif")


@pytest.fixture(scope="module")
def no_target(tmp_path_factory: pytest.TempPathFactory) -> Path:
    records = [r for r in dataset_records("case-2.mcap") if r.topic != TARGET_TOPIC]
    return write_log(records, tmp_path_factory.mktemp("no-target") / "case-2.mcap", "mcap")


def _table6(tmp_path: Path, *args: str) -> dict[str, dict[str, float]]:
    out = tmp_path / f"r{len(list(tmp_path.iterdir()))}.json"
    assert main(["resim", *args, "--set", "pid.kp=0.8", "--json", str(out)]) == 0
    return json.loads(out.read_text())["table6"]


def test_the_recorded_target_given_back_gives_the_original_table6(no_target: Path, tmp_path: Path) -> None:
    original = _table6(tmp_path, str(dataset_path("case-2.mcap")))
    given = _table6(tmp_path, str(no_target), "--target-deg", "325")
    assert given == original


def test_another_target_moves_the_recorded_row_as_uuvlab_score_scores_it(no_target: Path, tmp_path: Path) -> None:
    at_325 = _table6(tmp_path, str(no_target), "--target-deg", "325")
    at_326 = _table6(tmp_path, str(no_target), "--target-deg", "326")
    assert at_326["recorded"] != at_325["recorded"]
    # the independent route: uuvlab score of the same file with the same given target
    csv = tmp_path / "score.csv"
    db = tmp_path / "score.duckdb"
    assert main(["score", str(no_target), "--target-deg", "326", "--db", str(db), "--csv", str(csv)]) == 0
    row = pd.read_csv(csv).iloc[0]
    for figure in ("max_abs_deviation_deg", "mean_deviation_deg", "std_deviation_deg"):
        assert at_326["recorded"][figure] == pytest.approx(row[figure], abs=1e-9)
    assert at_326["baseline"] == at_325["baseline"]  # the scenario's world keeps its own target


def test_a_bad_target_is_one_line_and_exit_2(no_target: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["resim", str(no_target), "--target-deg", "north"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--target-deg" in err


def test_a_sweep_refuses_a_target_rather_than_ignoring_it(no_target: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["resim", str(no_target), "--sweep", "pid.kp=0.4:0.8:2", "--target-deg", "325"]) == 2
    assert "--target-deg" in capsys.readouterr().err


def test_a_recording_that_never_arrives_has_no_table6_and_does_not_crash(no_target: Path, tmp_path: Path) -> None:
    # 5 deg off the recorded 325: the recording never comes within the 2 deg band, so its
    # window is empty and it has no Table 6; the baseline (the scenario's target) has one
    out = tmp_path / "r.json"
    assert main(["resim", str(no_target), "--target-deg", "330", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["table6"]["recorded"]["max_abs_deviation_deg"] is None
    assert doc["table6"]["baseline"]["max_abs_deviation_deg"] is not None
    assert doc["credibility"]["table6_diff"]["max_abs_deviation_deg"] is None  # unknown, not a number
    assert doc["credibility"]["verdict"] == "EXACT"  # the commands still match bit for bit
