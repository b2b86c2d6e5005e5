"""world="log": a dataset copy with the scenario removed from /uuvlab/config (written by the
real writers, nothing else changed) is re-simulated in a world reconstructed from its own
data with B's identified yaw model; its credibility is CLOSE, its what-if estimate is near
(0.05 deg for mean and std, 0.25 for the peak) the answer the recorded scenario gives (an
independent route), and the estimate's ensemble band, widened by the world's error as the
baseline measures it, holds that answer."""

from __future__ import annotations

import json
from collections.abc import Callable
from functools import cache
from pathlib import Path

import pytest

from uuvlab.cli import main
from uuvlab.logs import open_log
from uuvlab.resim import ResimResult, resim

from .conftest import dataset_path

TABLE6 = ("max_abs_deviation_deg", "mean_deviation_deg", "std_deviation_deg")
SETTING = {"pid.kp": 0.8}


@cache
def _both(filename: str, copy: Path) -> tuple[ResimResult, ResimResult]:
    reconstructed = resim(open_log(copy, cache=False), SETTING, ensemble=6)
    exact = resim(open_log(dataset_path(filename), cache=False), SETTING)
    return reconstructed, exact


@pytest.mark.parametrize("filename", ["01-case1-left.bag", "case-2.mcap"])
def test_reconstructed_world_is_close_and_its_band_holds_the_scenario_answer(
    filename: str, copy_without_scenario: Callable[[str], Path]
) -> None:
    got, exact = _both(filename, copy_without_scenario(filename))
    assert got.world.kind == "log" and exact.world.kind == "scenario"  # auto chose by what the log holds
    assert exact.credibility.verdict == "EXACT"
    assert got.credibility.verdict == "CLOSE", got.credibility
    assert got.credibility.replay_verdict == "DIVERGED"  # another world: not the same commands
    truth = exact.table6()["whatif"]
    # the estimate (recorded + what-if - baseline) near the scenario world's answer: within 0.05 deg for
    # the mean and std, 0.25 deg for the peak (one sample of a noisy run: it moves with the noise)
    for key, tol in zip(TABLE6, (0.25, 0.05, 0.05)):
        assert abs(got.estimate[key] - truth[key]) <= tol, (key, got.estimate[key], truth[key])
    # the estimate's band (ensemble pairs, widened by the baseline's measured error) holds that answer
    err = got.world_error
    for key in TABLE6:
        assert err[key] == pytest.approx(abs(got.table6()["baseline"][key] - got.table6()["recorded"][key]))
        lo, hi = got.estimate_band[key]
        assert lo <= truth[key] <= hi, (key, lo, truth[key], hi)
        lo, hi = got.band[key]  # the what-if's own band (its runs, widened alike) holds it too
        assert lo <= truth[key] <= hi, (key, lo, truth[key], hi)
    # the model is B's, with its intervals; M_psi near the scenario's 0.59 kg m^2
    m = got.model
    assert m is not None and m.yaw_inertia_kgm2.ci95_lo < m.yaw_inertia_kgm2.value < m.yaw_inertia_kgm2.ci95_hi
    assert abs(m.yaw_inertia_kgm2.value - 0.59) / 0.59 < 0.05
    assert len(got.ensemble) == len(got.ensemble_baselines) == 6


def test_ensemble_runs_are_reproducible_and_differ_from_each_other(
    copy_without_scenario: Callable[[str], Path],
) -> None:
    got, _exact = _both("case-2.mcap", copy_without_scenario("case-2.mcap"))
    assert len(set(got.ensemble_seeds)) == 6
    stds = [r["std_deviation_deg"] for r in got.ensemble]
    assert len(set(stds)) > 1  # the drawn parameters move the closed loop
    again = resim(open_log(copy_without_scenario("case-2.mcap"), cache=False), SETTING, ensemble=2)
    assert [r["std_deviation_deg"] for r in again.ensemble] == stds[:2]


def test_cli_world_log_json_has_the_model_with_intervals(
    tmp_path: Path, copy_without_scenario: Callable[[str], Path], capsys: pytest.CaptureFixture[str]
) -> None:
    js = tmp_path / "r.json"
    code = main(
        ["resim", str(copy_without_scenario("case-2.mcap")), "--world", "log", "--set", "pid.kp=0.8", "--json", str(js)]
    )
    text = capsys.readouterr().out
    assert code == 0
    assert "credibility: CLOSE" in text and "model: M_psi" in text
    doc = json.loads(js.read_text())
    assert doc["world"]["kind"] == "log" and doc["credibility"]["verdict"] == "CLOSE"
    for key in ("yaw_inertia_kgm2", "yaw_damping_linear", "yaw_damping_quadratic"):
        lo, hi = doc["model"][key]["ci95"]
        assert lo <= doc["model"][key]["value"] <= hi
