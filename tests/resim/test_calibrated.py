"""Issue 23: honest answers where the log cannot tell everything.

Logs written for it by the real writers: paper-case-2 with the scenario and the simulator's
ground truth (/sim/*) taken out (a real vehicle records neither); the same with no
/uuvlab/config at all (another controller's log); a constant-heading run with nothing to
excite the yaw; a target the heading never reaches (a recording that scores nothing).
"""

from __future__ import annotations

import math
import subprocess
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from uuvlab.logs import open_log
from uuvlab.logs.contract import Record
from uuvlab.logs.writers import write_log
from uuvlab.onboard.topics import CONFIG_TOPIC
from uuvlab.resim import ResimResult, resim
from uuvlab.resim.errors import UnusableLogError
from uuvlab.resim.validation import fit_pct
from uuvlab.sim import simulate
from uuvlab.sim.scenarios import Scenario

from .conftest import dataset_records, without_scenario

TABLE6 = ("max_abs_deviation_deg", "mean_deviation_deg", "std_deviation_deg")


def _no_sim(records: list[Record]) -> list[Record]:
    return [r for r in records if not r.topic.startswith("/sim/")]


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("issue23")
    c2 = without_scenario(dataset_records("case-2.mcap"))
    steady = Scenario(
        "steady", "constant heading on the axis, no noise", mode="paper", duration_s=30.0,
        legs=((160.0, 0.0),), initial_heading_deg=0.0, target_heading_deg=0.0,
    )  # fmt: skip
    return {
        "no-gt": write_log(_no_sim(c2), root / "c2-nogt.mcap", "mcap"),
        "with-gt": write_log(c2, root / "c2-gt.mcap", "mcap"),
        "foreign": write_log([r for r in _no_sim(c2) if r.topic != CONFIG_TOPIC], root / "c2-foreign.mcap", "mcap"),
        "steady": write_log(without_scenario(_no_sim(list(simulate(steady).records))), root / "steady.mcap", "mcap"),
    }


@cache
def _result(path: Path, **kw: object) -> ResimResult:
    return resim(open_log(path, cache=False), {"pid.kp": 0.35}, **kw)  # type: ignore[arg-type]


def test_fit_pct_is_the_system_identification_convention() -> None:
    y = np.array([0.0, 1.0, 2.0, 3.0])  # mean 1.5; |y - mean| = sqrt(2.25 + 0.25 + 0.25 + 2.25) = sqrt(5)
    y_hat = np.array([0.0, 1.0, 2.0, 4.0])  # |y - y_hat| = 1
    assert fit_pct(y, y_hat) == pytest.approx(100.0 * (1.0 - 1.0 / math.sqrt(5.0)))  # 55.28 %
    assert fit_pct(y, y) == 100.0
    assert math.isnan(fit_pct(np.ones(4), np.ones(4)))  # y does not vary: no fit to speak of


def test_world_log_reads_no_ground_truth_unless_asked(logs: dict[str, Path]) -> None:
    got = _result(logs["with-gt"])
    assert not got.world.ground_truth_read and "ground truth not read" in got.world.describe()
    prior = got.world.surge
    # the walls tell the speed: paper-case-2 runs at 1.0 m/s (the cruise thrust alone would say 0.33)
    assert prior.spans and "walls" in prior.source and abs(prior.value_mps - 1.0) < 0.1
    asked = _result(logs["with-gt"], use_ground_truth=True)
    assert asked.world.ground_truth_read and asked.world.surge.observed and not asked.ends
    assert asked.world.surge.value_mps == 1.0


def test_no_ground_truth_gets_the_direction_right_and_a_band_from_the_prior(logs: dict[str, Path]) -> None:
    got = _result(logs["no-gt"])
    # the truth (the recorded scenario re-run with kp=0.35, tests/resim/test_resim's EXACT world):
    # std 1.058, max 4.084: twice as bad as recorded (0.482, 1.990); the old 0.33 m/s world said better
    assert got.effect["std_deviation_deg"] > 0.2 and got.effect["max_abs_deviation_deg"] > 0.5
    assert got.distinguishable["std_deviation_deg"] and got.distinguishable["max_abs_deviation_deg"]
    assert len(got.ends) == 2  # the what-if re-simulated at both ends of the surge prior
    lo, hi = got.effect_band["std_deviation_deg"]
    assert lo < got.effect["std_deviation_deg"] < hi and lo > 0
    assert set(got.credibility.surge_swing) == set(TABLE6)
    d = got.to_dict()
    assert d["effect"]["distinguishable"]["std_deviation_deg"] is True
    assert d["world"]["ground_truth_read"] is False and d["world"]["surge_prior"]["spans"] is True
    assert d["credibility"]["verdict"] in ("CLOSE", "POOR") and d["estimate"]["passed"] in (True, False)


def test_a_prior_the_answer_swings_over_cannot_be_close(logs: dict[str, Path]) -> None:
    got = _result(logs["no-gt"], surge_mps=(0.2, 1.5))
    swing = got.credibility.surge_swing
    assert any(swing[k] > got.credibility.bounds[k] for k in TABLE6), swing
    assert got.credibility.verdict == "POOR"
    assert any("swings over the surge prior" in r for r in got.credibility.reasons)
    narrow = _result(logs["no-gt"])
    for k in TABLE6:  # the wide prior widens the band
        assert got.effect_band[k][1] - got.effect_band[k][0] >= narrow.effect_band[k][1] - narrow.effect_band[k][0]


def test_a_foreign_controllers_log_is_answered_in_its_own_mode(logs: dict[str, Path]) -> None:
    got = _result(logs["foreign"])
    assert got.world.controller == "foreign" and got.credibility.controller == "foreign"
    out = subprocess.run(
        [sys.executable, "-m", "uuvlab.cli", "resim", str(logs["foreign"]), "--set", "pid.kp=0.35"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "mode: what uuvlab's controller would do on this identified vehicle" in out.stdout
    assert "\nestimate " not in out.stdout  # nothing of another controller's run to carry the change onto
    assert out.stderr == ""  # no numpy RuntimeWarning, nothing else


def test_a_constant_heading_log_is_refused_with_the_reason(logs: dict[str, Path]) -> None:
    with pytest.raises(UnusableLogError, match="cannot be identified"):
        resim(open_log(logs["steady"], cache=False), {"pid.kp": 0.8})
    out = subprocess.run(
        [sys.executable, "-m", "uuvlab.cli", "resim", str(logs["steady"]), "--set", "pid.kp=0.8"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert out.returncode == 2 and out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot be identified" in lines[0], out.stderr


def test_a_recording_that_scores_nothing_gets_an_answer_not_a_crash(logs: dict[str, Path]) -> None:
    log = open_log(logs["no-gt"], cache=False).with_target([(0.0, 145.0)])  # never reached: no Table 6
    with pytest.raises(UnusableLogError, match="scores nothing"):
        resim(log, {"pid.kp": 0.8})
    out = subprocess.run(
        [sys.executable, "-m", "uuvlab.cli", "resim", str(logs["no-gt"]), "--surge-mps", "0:1"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1  # a bad request: one line, not exit 3


def test_a_sweep_ranks_settings_and_marks_ties_where_bands_overlap() -> None:
    import pandas as pd

    from uuvlab.campaign.sweep import rank_settings

    by = "std_deviation_deg"
    table = pd.DataFrame(
        {
            "setting": ["kp=0.4", "kp=0.6", "kp=0.8"],
            f"mean_{by}": [2.0, 1.0, 1.1],
            f"band_{by}": [(1.9, 2.1), (0.9, 1.2), (1.15, 1.3)],  # 0.6 and 0.8 overlap; 0.4 stands apart
        }
    )
    got = rank_settings(table, by)
    assert list(got["rank"]) == [3, 1, 2]
    assert list(got["tied"]) == ["", "2", "1"]


ARDUSUB = Path(__file__).resolve().parents[1] / "data" / "ardusub"


def _resim_cli(path: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "uuvlab.cli", "resim", str(path), "--set", "pid.kp=0.35", *extra],
        capture_output=True, text=True, check=False,
    )  # fmt: skip


@pytest.mark.parametrize("extra", [[], ["--thrust-n-per-unit", "40"]])
def test_ardusub_small_bin_is_refused_with_the_reason(extra: list[str]) -> None:
    # flown in MANUAL: its Table 6 is NOT EVALUATED, so no baseline to judge a world by (before
    # that, M_psi 36.9 [-731, 805] was called CLOSE)
    out = _resim_cli(ARDUSUB / "small.BIN", *extra)
    assert out.returncode == 2 and out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "the recording's Table 6 is NOT EVALUATED: no heading controller engaged" in lines[0]


def test_a_what_if_in_newtons_on_normalised_commands_needs_a_thrust_curve(tmp_path: Path) -> None:
    # A Gazebo-style bag whose thruster inputs are normalised commands in [-1, 1] (tests/logs/foreign.py)
    from tests.logs.foreign import write_tracking_bag

    bag = write_tracking_bag(tmp_path / "helix")
    assert open_log(bag, cache=False).thrust_unit == "normalised"
    out = _resim_cli(bag)
    assert out.returncode == 2 and out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "thruster commands are normalised (not newtons)" in lines[0], out.stderr
    assert "--thrust-n-per-unit" in lines[0]
