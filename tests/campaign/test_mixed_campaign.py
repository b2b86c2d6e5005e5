"""The acceptance check of issue 14: one ``uuvlab score`` run over a campaign folder mixing
uuvlab dataset logs, a foreign Gazebo-style BlueROV2 bag whose map is in campaign.toml, and
the real ArduSub DataFlash and MAVLink logs.

Scored through the real CLI entry point (``uuvlab.cli.main``). Every run gets Table 6 figures
and none is an ERROR; each ArduSub row equals what ``uuvlab score`` gives for that file alone;
the Gazebo run's figures are worked out by hand from the heading the bag was written with.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import math
import re
import shutil
from pathlib import Path

import pandas as pd
import pytest

from tests.logs import gazebo as gz
from uuvlab.campaign.store import ResultStore, latest_per_run
from uuvlab.campaign.verdict import ERROR, verdict
from uuvlab.cli import main
from uuvlab.metrics.score import FIGURE_NAMES

REPO = Path(__file__).resolve().parents[2]
ARDUSUB = REPO / "tests" / "data" / "ardusub"
TABLE6 = ("max_abs_deviation_deg", "mean_deviation_deg", "std_deviation_deg")
GZ_RUN = "foreign/gz"
ARDUSUB_SHA = {
    "small.BIN": "296b1caf26e034ae9676219f5e02c3051b0a26445216017db4a222e5b10a9ade",
    "small.tlog": "eff77a4cf881aa46316c15695b9d59d848ebc72d5edef9622230e5378dc0e1a7",
}


def _cli(*argv: str) -> tuple[int, str]:
    """``uuvlab ARGV`` through the real entry point, in this process: exit status and what it printed."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(list(argv))
    return code, buf.getvalue()


def _score(target: Path, db: Path) -> tuple[int, str]:
    return _cli("score", str(target), "--db", str(db), "--workers", "0", "--quiet")


def _runs(db: Path) -> pd.DataFrame:
    with ResultStore(db, read_only=True) as store:
        return latest_per_run(store.runs()).set_index("run_key")


def _map_inline(suggested: str, run: str) -> str:
    """The map ``inspect --suggest-map`` printed, as the run's inline table of campaign.toml
    (each ``[signal]`` / ``[[signal]]`` header moved under ``runs."<run>".topic_map``)."""
    return re.sub(r"^(\[\[?)", rf'\1runs."{run}".topic_map.', suggested, flags=re.MULTILINE)


@pytest.fixture(scope="module")
def scored(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, str, pd.DataFrame]:
    """The mixed folder scored in one ``uuvlab score`` run: its exit status, output and runs."""
    root = tmp_path_factory.mktemp("campaign") / "mixed"
    (root / "uuvlab").mkdir(parents=True)
    shutil.copy(REPO / "datasets" / "paper" / "case-1.bag", root / "uuvlab" / "case-1.bag")
    shutil.copy(REPO / "datasets" / "pool-campaign" / "04-compass-10hz.mcap", root / "uuvlab" / "10hz.mcap")
    (root / "foreign").mkdir()
    gz.write_gazebo_bag(root / GZ_RUN, duration_s=12.0)
    code, suggested = _cli("inspect", str(root / GZ_RUN), "--suggest-map", "--no-cache")
    assert code == 0
    (root / "ardusub").mkdir()
    for name in ("small.BIN", "small.tlog"):
        shutil.copy(ARDUSUB / name, root / "ardusub" / name)
    (root / "campaign.toml").write_text('name = "mixed"\n\n' + _map_inline(suggested, GZ_RUN))
    db = root.parent / "mixed.duckdb"
    with pytest.MonkeyPatch.context() as mp:  # module-scoped: conftest's per-test private cache is not set yet
        mp.setenv("UUVLAB_CACHE_DIR", str(root.parent / "cache"))
        code, out = _score(root, db)
    after = {name: hashlib.sha256((root / "ardusub" / name).read_bytes()).hexdigest() for name in ARDUSUB_SHA}
    assert after == ARDUSUB_SHA  # the input logs are never modified (their digests in tests/data/ardusub/README.md)
    return code, out, _runs(db)


def test_one_score_run_scores_uuvlab_foreign_and_ardusub_logs(
    scored: tuple[int, str, pd.DataFrame], tmp_path: Path
) -> None:
    code, out, runs = scored
    assert set(runs.index) == {
        "uuvlab/case-1.bag",
        "uuvlab/10hz.mcap",
        GZ_RUN,
        "ardusub/small.BIN",
        "ardusub/small.tlog",
    }, out
    for key, row in runs.iterrows():
        assert verdict(row["status"], row["passed"]) != ERROR, f"{key}: {row['error']}"
        if key.startswith("ardusub/"):  # both flown in MANUAL: no heading controller, nothing to judge
            assert row["status"] == "not_evaluated" and "MANUAL" in row["not_evaluated_reason"], key
            assert all(pd.isna(row[f]) for f in TABLE6), f"{key}: Table 6 beside NOT EVALUATED"
        else:
            assert all(pd.notna(row[f]) for f in TABLE6), f"{key}: no Table 6 figures"
    assert code == 0, out  # 1 would say a run could not be scored; NOT EVALUATED is a result
    assert "5 runs: 2 passed, 1 failed, 2 not evaluated, 0 could not be scored" in out
    # the 10 Hz compass run limit-cycles (std > 3 deg): the one FAIL, by design of the dataset
    assert not runs.loc["uuvlab/10hz.mcap", "passed"] and runs.loc["uuvlab/10hz.mcap", "std_deviation_deg"] > 3.0
    assert runs.loc[GZ_RUN, "target_source"] == "topic"

    for name in ("small.BIN", "small.tlog"):
        db = tmp_path / f"alone-{name}.duckdb"
        assert _score(ARDUSUB / name, db)[0] == 0
        (alone,) = _runs(db).to_dict("records")
        row = runs.loc[f"ardusub/{name}"].to_dict()
        assert row["sha256"] == ARDUSUB_SHA[name]
        for k in (*FIGURE_NAMES, "sha256", "status", "passed", "target_source"):
            assert row[k] == alone[k] or (pd.isna(row[k]) and pd.isna(alone[k])), (name, k, row[k], alone[k])


def test_the_gazebo_run_scores_as_worked_out_by_hand(scored: tuple[int, str, pd.DataFrame]) -> None:
    """Heading 60 - 20 exp(-t/3) at 10 Hz (sim time), target 60: the default window starts at the
    first reading within 2 deg (t = 7.0 s, 3 ln 10 = 6.91 s being between readings) and runs to
    the last reading (11.9 s); the deviation there is -20 exp(-t/3)."""
    row = scored[2].loc[GZ_RUN]
    e = [-20.0 * math.exp(-(k / 10) / 3.0) for k in range(70, 120)]
    mean = sum(e) / len(e)
    std = math.sqrt(sum((x - mean) ** 2 for x in e) / len(e))
    assert row["window_samples"] == len(e)
    assert 0.0 <= row["window_start_s"] <= row["window_end_s"] <= row["duration_s"]
    assert row["max_abs_deviation_deg"] == pytest.approx(20.0 * math.exp(-7.0 / 3.0), abs=1e-6)
    assert row["mean_deviation_deg"] == pytest.approx(mean, abs=1e-6)
    assert row["std_deviation_deg"] == pytest.approx(std, abs=1e-6)
