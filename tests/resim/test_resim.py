"""resim on the committed datasets: the baseline reproduces every recording bit for bit (EXACT),
and a what-if equals simulate() of the same scenario and seed with that setting, reached
independently (the scenario's own controller overrides, written to a file and read back)."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import pytest

from uuvlab.datasets import DATASETS
from uuvlab.logs import open_log
from uuvlab.logs.model import MissionLog
from uuvlab.logs.writers import write_log
from uuvlab.metrics import score_run
from uuvlab.resim import ResimError, UnusableLogError, log_of_records, resim
from uuvlab.sim import get_scenario, simulate

ROOT = Path(__file__).resolve().parents[2] / "datasets"
TABLE6 = ("max_abs_deviation_deg", "mean_deviation_deg", "std_deviation_deg")


def _path(filename: str) -> Path:
    ds = next(d for d in DATASETS if d.filename == filename)
    return ROOT / ds.folder / ds.filename


# Every dataset is short (50-90 s); there are no one-hour logs among them.
@pytest.mark.parametrize("filename", [d.filename for d in DATASETS])
def test_every_dataset_re_simulates_exactly(filename: str) -> None:
    log = open_log(_path(filename), cache=False)
    result = resim(log)
    cred = result.credibility
    assert cred.verdict == "EXACT", (filename, cred)
    # 24 values (plan, control, thrusters) and the 3 links a recording holds since issue 22
    # (plan.target_stamp_ns, plan.range_order, control.target_stamp_ns)
    assert cred.replay_verdict == "IDENTICAL" and cred.signals_identical == cred.signals_compared == 27
    assert cred.heading_rms_deg == 0.0 and set(cred.table6_diff.values()) == {0.0}
    assert result.world.kind == "scenario"
    # no setting changed: the what-if is the baseline, which is the recording
    assert result.table6()["whatif"] == result.table6()["baseline"] == result.table6()["recorded"]


@pytest.mark.parametrize("filename", ["01-case1-left.bag", "case-2.mcap"])
@pytest.mark.parametrize("setting", [{"pid.kp": 0.8}, {"planner.planning_distance_m": 5.0}])
def test_whatif_table6_equals_an_independent_simulation(
    filename: str, setting: dict[str, float], tmp_path: Path
) -> None:
    ds = next(d for d in DATASETS if d.filename == filename)
    result = resim(open_log(_path(filename), cache=False), setting)
    base = get_scenario(ds.scenario)
    sc = replace(base, controller_overrides=base.controller_overrides + tuple(setting.items()))
    written = write_log(simulate(sc, duration_s=ds.duration_s).records, tmp_path / "independent.mcap", "mcap")
    expected = score_run(open_log(written, cache=False)).figures
    got = result.table6()["whatif"]
    for key in TABLE6:
        assert math.isclose(got[key], expected[key], rel_tol=0.0, abs_tol=1e-9), (key, got[key], expected[key])
    assert got["passed"] == expected["passed"]
    # the setting did change the closed loop: the vehicle moved differently
    assert result.whatif.score.figures["std_deviation_deg"] != result.baseline.score.figures["std_deviation_deg"]
    assert result.credibility.verdict == "EXACT"


def _without_scenario(log: MissionLog) -> MissionLog:
    doc = json.loads(log.config_json or "{}")
    doc.pop("scenario")
    return MissionLog(log.meta, log.tables, list(log.issues), json.dumps(doc), log.signal_map)


def test_scenario_world_needs_a_recorded_scenario() -> None:
    log = _without_scenario(open_log(_path("case-3"), cache=False))
    with pytest.raises(UnusableLogError, match=r"case-3: cannot re-simulate: no scenario in /uuvlab/config"):
        resim(log, world="scenario")


def test_bad_settings_are_refused_naming_the_key() -> None:
    log = open_log(_path("case-3"), cache=False)
    with pytest.raises(ResimError, match=r"pid\.nope"):
        resim(log, {"pid.nope": 1.0})
    with pytest.raises(ResimError, match="world"):
        resim(log, world="moon")


def test_result_as_data_has_the_issue_keys_and_every_series() -> None:
    result = resim(open_log(_path("case-3"), cache=False), {"pid.kp": 0.7})
    d = json.loads(json.dumps(result.to_dict()))
    assert {"world", "credibility", "model", "table6"} <= set(d)
    assert d["credibility"]["verdict"] == "EXACT" and d["model"] is None
    for run in ("recorded", "baseline", "whatif"):
        assert set(d["table6"][run]) == {*TABLE6, "passed"}
    frame = result.to_pandas()
    assert frame["run"].tolist() == ["recorded", "baseline", "whatif"]
    assert frame.loc[2, "std_deviation_deg"] == result.whatif.score.figures["std_deviation_deg"]
    series = result.whatif.series()
    assert set(series) == {"heading", "alpha3", "lateral", "thrusts"}
    assert len(series["heading"]) == len(result.whatif.log.heading) > 1000


def test_a_seed_changes_the_noise_of_both_runs_alike() -> None:
    log = open_log(_path("01-case1-left.bag"), cache=False)
    result = resim(log, {"pid.kp": 0.8}, seed=99)
    assert result.seed == 99
    assert result.credibility.verdict != "EXACT"  # other noise: the recording is not reproduced
    base = get_scenario("pool-case-1")
    sc = replace(base, controller_overrides=base.controller_overrides + (("pid.kp", 0.8),))
    expected = score_run(log_of_records(simulate(sc, seed=99, duration_s=60.0).records, "x")).figures
    assert result.table6()["whatif"]["std_deviation_deg"] == expected["std_deviation_deg"]
