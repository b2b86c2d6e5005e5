"""Closed-loop sweeps into the campaign store, through the real CLI: ``uuvlab score`` the recorded
runs, ``uuvlab resim LOGS --sweep``, then ``uuvlab compare`` between the two."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from uuvlab.campaign.store import ResultStore
from uuvlab.campaign.sweep import parse_sweep, resim_sweep
from uuvlab.cli import main
from uuvlab.errors import UsageError
from uuvlab.logs import open_log
from uuvlab.metrics import ScoreSettings, Window
from uuvlab.resim import resim

from .conftest import ROOT

# A short subset of the pool campaign (60 s runs), judged from 20 s on as its campaign.toml says.
RUNS = ("01-case1-left.bag", "03-case3-axis.mcap", "05-calm.bag")
PATHS = [str(ROOT / "pool-campaign" / r) for r in RUNS]


def test_sweep_lands_in_the_store_and_compares_with_the_recorded_campaign(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = str(tmp_path / "s.duckdb")
    assert main(["score", *PATHS, "--db", db, "--workers", "0", "--quiet"]) == 0
    assert main(["resim", *PATHS, "--sweep", "pid.kp=0.53,0.8", "--db", db]) == 0
    printed = capsys.readouterr().out
    assert "best by std_deviation_deg: " in printed
    with ResultStore(db, read_only=True) as store:
        assert set(store.campaigns()) == {
            "pool-campaign",
            "pool-campaign resim pid.kp=0.53",
            "pool-campaign resim pid.kp=0.8",
        }
        recorded = store.runs("pool-campaign").set_index("run_key")
        same = store.runs("pool-campaign resim pid.kp=0.53").set_index("run_key")
        other = store.runs("pool-campaign resim pid.kp=0.8").set_index("run_key")
    assert sorted(same.index) == sorted(other.index) == sorted(RUNS)
    # kp = 0.53 is the recorded gain: the what-if is the recording, figure for figure
    for key in ("max_abs_deviation_deg", "mean_deviation_deg", "std_deviation_deg", "passed"):
        assert same[key].to_dict() == recorded[key].to_dict(), key
    # kp = 0.8: the closed-loop what-if scored with the campaign's window (from 20 s)
    settings = ScoreSettings(window=Window.from_time(20.0))
    expected = resim(open_log(PATHS[0], cache=False), {"pid.kp": 0.8}, settings=settings).whatif.score.figures
    assert math.isclose(other["std_deviation_deg"].to_dict()[RUNS[0]], expected["std_deviation_deg"], abs_tol=1e-12)
    assert other.loc[RUNS[0], "std_deviation_deg"] != recorded.loc[RUNS[0], "std_deviation_deg"]
    assert main(["compare", "pool-campaign", "pool-campaign resim pid.kp=0.53", "--db", db]) == 0
    assert "matched 3 of 3 (A) / 3 (B) runs: 0 better, 0 worse, 3 same" in capsys.readouterr().out
    assert main(["compare", "pool-campaign", "pool-campaign resim pid.kp=0.8", "--db", db]) == 0
    assert "matched 3 of 3" in capsys.readouterr().out


def test_workers_give_the_same_rows_and_the_best_setting_is_the_lowest_mean(tmp_path: Path) -> None:
    # one log, three settings, two workers: the settings are shared out, each share with its own baseline
    grid = {"pid.kp": [0.4, 0.6, 0.8]}
    with ResultStore(tmp_path / "a.duckdb") as a, ResultStore(tmp_path / "b.duckdb") as b:
        here = resim_sweep(PATHS[:1], grid, store=a)
        there = resim_sweep(PATHS[:1], grid, store=b, workers=2)
    cols = ["campaign", "run_key", "std_deviation_deg", "max_abs_deviation_deg", "credibility"]
    ordered = [df[cols].sort_values("campaign").reset_index(drop=True) for df in (here.runs, there.runs)]
    assert ordered[0].equals(ordered[1]) and len(ordered[0]) == 3
    means = here.settings.set_index("setting")["mean_std_deviation_deg"]
    assert here.best is not None and here.best["mean_std_deviation_deg"] == means.min()
    assert set(here.runs["credibility"]) == {"EXACT"}
    # the baseline simulated once and reused gives what a fresh resim gives
    fresh = resim(
        open_log(PATHS[0], cache=False), {"pid.kp": 0.6}, settings=ScoreSettings(window=Window.from_time(20.0))
    )
    row = here.runs[here.runs["setting"] == "pid.kp=0.6"].iloc[0]
    assert row["std_deviation_deg"] == fresh.whatif.score.figures["std_deviation_deg"]


def test_sweep_specs() -> None:
    grid = parse_sweep(["pid.kp=0.4:0.8:5", "pid.kd=0,0.1"])
    assert [round(v, 12) for v in grid["pid.kp"]] == [0.4, 0.5, 0.6, 0.7, 0.8]
    assert grid["pid.kd"] == [0.0, 0.1]
    for bad in ("pid.kp", "pid.kp=0.4:0.8", "pid.kp=0.4:0.8:0", "pid.kp=a,b"):
        with pytest.raises(UsageError, match="--sweep"):
            parse_sweep([bad])


def test_the_best_setting_comes_with_its_ensemble_band(tmp_path: Path) -> None:
    with ResultStore(tmp_path / "e.duckdb") as store:
        result = resim_sweep(PATHS[:1], {"pid.kp": [0.8]}, store=store, ensemble=2)
    assert result.best is not None
    lo, hi = result.best["band_std_deviation_deg"]
    assert lo < hi  # fresh noise seeds move a pool run's figure
    assert lo <= result.best["mean_std_deviation_deg"] <= hi
