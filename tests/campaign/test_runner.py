"""Campaign scoring end to end: real logs, the real CLI, Dask, DuckDB."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import duckdb
import pytest

from uuvlab.campaign.plan import find_runs, plan_campaign
from uuvlab.campaign.store import ResultStore
from uuvlab.logs import errors as log_errors
from uuvlab.logs import open_log
from uuvlab.metrics import score_run
from uuvlab.metrics.score import FIGURE_NAMES

from .conftest import CAMPAIGN, figures_by_key

UUVLAB = [sys.executable, "-m", "uuvlab.cli"]


def run_cli(*args: str, cwd: Path, timeout: float = 240) -> subprocess.CompletedProcess:
    # cwd is also the workspace, so the default store (the workspace's uuvlab.duckdb, shared
    # with the dashboard) is cwd/uuvlab.duckdb
    env = {**os.environ, "UUVLAB_WORKSPACE": str(cwd)}
    return subprocess.run(UUVLAB + list(args), cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def db_rows(db: Path, sql: str = "SELECT * FROM runs ORDER BY run_key") -> list:
    con = duckdb.connect(str(db), read_only=True)
    try:
        cur = con.execute(sql)
        names = [d[0] for d in cur.description]
        return [dict(zip(names, r)) for r in cur.fetchall()]
    finally:
        con.close()


def test_bad_campaign_toml_is_a_clear_error(tmp_path: Path, campaign_dir: Path):
    folder = tmp_path / "c"
    folder.mkdir()
    (folder / "a.bag").write_bytes((campaign_dir / "case1.bag").read_bytes())
    (folder / "campaign.toml").write_text("[thresholds]\nmax_std = 3\n")
    r = run_cli("score", str(folder), "--db", str(tmp_path / "x.duckdb"), "--workers", "0", cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "campaign.toml: thresholds.max_std" in r.stderr and "unknown key" in r.stderr
    assert not (tmp_path / "x.duckdb").exists()


@pytest.mark.slow
def test_campaign_scores_then_skips_and_reports(tmp_path: Path, campaign_dir: Path):
    db = tmp_path / "uuvlab.duckdb"
    r = run_cli("score", str(campaign_dir), "--workers", "2", "--csv", "out.csv", "--html", "out.html", cwd=tmp_path)
    # The damaged bag is recorded with its error; the others are scored: exit 1.
    assert r.returncode == 1, r.stderr
    assert (
        "5 runs: 3 passed, 1 failed, 0 not evaluated, 1 could not be scored (5 scored now, 0 already in the database)"
        in r.stdout
    )
    rows = db_rows(db)
    assert len(rows) == 5
    by_key = {row["run_key"]: row for row in rows}
    broken = by_key["broken.bag"]
    # the row names the file (run_key, path); its error says what is wrong without repeating it
    assert broken["status"] == "error" and broken["error"] and broken["std_deviation_deg"] is None
    assert "broken.bag" not in broken["error"]
    assert issubclass(getattr(log_errors, broken["error_class"]), log_errors.LogError) and "\n" not in broken["error"]
    # Every scored row equals scoring the same file directly, in this process, without the campaign machinery.
    # the result key: the settings, and the target campaign.toml gives (a changed target scores again)
    keys = {t.path: t.config_hash for t in plan_campaign([str(campaign_dir)])}
    for name, *_ in CAMPAIGN:
        direct = score_run(open_log(campaign_dir / name, cache=False)).to_dict()
        row = next(x for x in rows if x["path"] == str(campaign_dir / name))
        assert row["status"] == "ok" and row["code_version"] and row["config_hash"] == keys[row["path"]]
        assert row["sha256"] == direct["sha256"]
        for k in FIGURE_NAMES:
            assert row[k] == pytest.approx(direct[k]) if isinstance(direct[k], float) else row[k] == direct[k], k
        assert json.loads(row["score_json"])["std_deviation_deg"] == pytest.approx(direct["std_deviation_deg"])
    # Table 6 is printed per run.
    assert "max|e| deg" in r.stdout and "ERROR" in r.stdout
    with open(tmp_path / "out.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == 5
    for col in (
        "path",
        "sha256",
        "max_abs_deviation_deg",
        "mean_deviation_deg",
        "std_deviation_deg",
        "settling_time_s",
        "passed",
    ):
        assert col in table[0]
    case1 = next(t for t in table if t["run_key"] == "case1.bag")
    assert case1["case_name"] == "I" and case1["as_expected"] in ("True", "False")
    assert float(case1["std_deviation_deg"]) == pytest.approx(by_key["case1.bag"]["std_deviation_deg"])
    page = (tmp_path / "out.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and "PASS" in page and "ERROR" in page
    assert "<script" not in page and "http" not in page.split("</style>")[1].replace("http-equiv", "")
    # Again: nothing is re-scored (the damaged file neither: same bytes, same error), and the
    # exit status still says a run of the campaign is ERROR in the store.
    again = run_cli("score", str(campaign_dir), "--workers", "1", cwd=tmp_path)
    assert (
        "5 runs: 3 passed, 1 failed, 0 not evaluated, 1 could not be scored (0 scored now, 5 already in the database)"
        in (again.stdout)
    ), again.stderr
    assert again.returncode == 1
    assert [(x["run_key"], x["scored_at"]) for x in db_rows(db)] == [(x["run_key"], x["scored_at"]) for x in rows]
    # Outputs are never overwritten silently.
    third = run_cli("score", str(campaign_dir), "--workers", "0", "--csv", "out.csv", cwd=tmp_path)
    assert third.returncode == 2 and "out.csv: exists already" in third.stderr


DATASETS = Path(__file__).resolve().parents[2] / "datasets"


def _kill_after(args: list, cwd: Path, lines: int) -> None:
    """Start ``uuvlab`` and SIGKILL it (and its Dask workers) after ``lines`` scored runs."""
    proc = subprocess.Popen(
        UUVLAB + args,
        cwd=cwd,
        env={**os.environ, "UUVLAB_WORKSPACE": str(cwd)},
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        start_new_session=True,
    )
    try:
        # no clock here: readline waits for the next scored run however busy the machine is, and
        # the test's own timeout bounds a campaign that never gets going
        seen = 0
        while seen < lines:
            line = proc.stdout.readline()
            if not line:
                break
            seen += line.startswith("scored")
        assert seen == lines, "the campaign did not get going"
    finally:
        # The CLI and its Dask worker processes share the new session: kill them all at once.
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        proc.stdout.close()
    assert proc.returncode == -signal.SIGKILL


#: A campaign of two folders with their campaign.toml, 8 runs (the 10 Hz compass run fails by
#: design): enough to kill the scoring in the middle and finish it; the 16 datasets score the same
#: way and cost twice the time, four times over (tests/campaign/test_mixed_campaign.py scores them all)
SUBSET = {
    "paper": ["campaign.toml", "case-1.bag", "case-2.mcap", "case-3"],
    "pool-campaign": ["campaign.toml", "01-case1-left.bag", "04-compass-10hz.mcap", "05-calm.bag", "08-dead-probe.mcap"]
    + ["13-bend.mcap"],
}


def _datasets_subset(root: Path) -> Path:
    import shutil

    for folder, names in SUBSET.items():
        (root / folder).mkdir(parents=True)
        for name in names:
            src, dst = DATASETS / folder / name, root / folder / name
            shutil.copytree(src, dst) if src.is_dir() else shutil.copy2(src, dst)
    return root


@pytest.mark.slow
def test_datasets_campaign_rescored_skipped_killed_and_finished(tmp_path: Path):
    campaign = _datasets_subset(tmp_path / "datasets")
    logs = find_runs([str(campaign)])
    n = len(logs)
    assert n == 8
    first = run_cli("score", str(campaign), cwd=tmp_path)
    # 04-compass-10hz fails by design (a limit cycle); a failed verdict is still a scored run.
    assert first.returncode == 0, first.stderr
    assert "campaign 'datasets'" in first.stdout and "FAIL" in first.stdout
    assert (
        f"{n} runs: {n - 1} passed, 1 failed, 0 not evaluated, 0 could not be scored ({n} scored now, 0 already"
        in first.stdout
    )
    assert "paper/case-1.bag" in first.stdout and "max|e| deg" in first.stdout
    again = run_cli("score", str(campaign), "--workers", "1", cwd=tmp_path)
    assert f"(0 scored now, {n} already in the database)" in again.stdout, again.stderr
    assert len(db_rows(tmp_path / "uuvlab.duckdb")) == n

    # A fresh scoring into a new database, killed with SIGKILL after three runs.
    db = tmp_path / "fresh.duckdb"
    _kill_after(["score", str(campaign), "--db", str(db), "--workers", "1", "--quiet"], tmp_path, 3)
    rows = db_rows(db)
    assert 3 <= len(rows) < n, "killed after the end, not in the middle"
    for row in rows:
        assert row["status"] == "ok" and row["score_json"] is not None
        assert all(
            row[k] is not None
            for k in (
                "max_abs_deviation_deg",
                "mean_deviation_deg",
                "std_deviation_deg",
                "passed",
                "sonar_valid_share_bow_left",
                "read_s",
            )
        )
    done = len(rows)
    r = run_cli("score", str(campaign), "--db", str(db), "--workers", "1", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (
        f"{n} runs: {n - 1} passed, 1 failed, 0 not evaluated, 0 could not be scored ({n - done} scored now, {done} already"
        in r.stdout
    )
    after = db_rows(db)
    assert sorted(x["run_key"] for x in after) == sorted(p.relative_to(campaign).as_posix() for _, p in logs)
    assert len({x["sha256"] for x in after}) == n
    # Same figures as the uninterrupted campaign.
    assert figures_by_key(after) == figures_by_key(db_rows(tmp_path / "uuvlab.duckdb"))


def _wait_for(path: Path, proc: subprocess.Popen[bytes]) -> None:
    """Until ``proc`` has written ``path``, or died: a condition, not a guess of how long a start takes."""
    while not path.exists() and proc.poll() is None:
        time.sleep(0.2)
    assert path.exists(), f"{path} did not appear (exit {proc.returncode})"


@pytest.mark.slow
def test_scoring_through_an_existing_dask_cluster_matches_the_default_path(tmp_path: Path, campaign_dir: Path):
    sched_file = tmp_path / "scheduler.json"
    dask = str(Path(sys.executable).with_name("dask"))
    procs = []
    try:
        procs.append(
            subprocess.Popen(
                [
                    dask,
                    "scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",
                    "--no-dashboard",
                    "--scheduler-file",
                    str(sched_file),
                ],
                cwd=tmp_path,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                start_new_session=True,
            )
        )
        _wait_for(sched_file, procs[0])
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        procs.append(
            subprocess.Popen(
                [
                    dask,
                    "worker",
                    address,
                    "--host",
                    "127.0.0.1",
                    "--nworkers",
                    "2",
                    "--nthreads",
                    "1",
                    "--no-dashboard",
                ],
                cwd=tmp_path,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                start_new_session=True,
            )
        )
        via_cluster = run_cli(
            "score", str(campaign_dir), "--db", "cluster.duckdb", "--scheduler", address, cwd=tmp_path
        )
        assert via_cluster.returncode == 1, via_cluster.stderr
        default = run_cli("score", str(campaign_dir), "--db", "local.duckdb", cwd=tmp_path)
        assert default.returncode == 1, default.stderr
    finally:
        for p in reversed(procs):
            os.killpg(p.pid, signal.SIGTERM)
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=10)
    a = figures_by_key(db_rows(tmp_path / "cluster.duckdb"))
    b = figures_by_key(db_rows(tmp_path / "local.duckdb"))
    assert len(a) == 5 and a == b


def test_compare_two_campaigns(tmp_path: Path, campaign_dir: Path):
    db = str(tmp_path / "c.duckdb")
    paths = [str(campaign_dir / "case1.bag"), str(campaign_dir / "case2.mcap")]
    for name, window in (("whole", "whole"), ("settled", "from:5")):
        r = run_cli("score", *paths, "--db", db, "--campaign", name, "--window", window, "--workers", "0", cwd=tmp_path)
        assert r.returncode == 0, r.stderr
    with ResultStore(db, read_only=True) as store:
        from uuvlab.campaign import compare_campaigns

        cmp = compare_campaigns(store, "whole", "settled")
        runs = {c: store.runs(c).set_index("run_key") for c in ("whole", "settled")}
    t = cmp.table.set_index("run_key")
    for key in ("case1.bag", "case2.mcap"):
        a, b = runs["whole"].loc[key, "std_deviation_deg"], runs["settled"].loc[key, "std_deviation_deg"]
        assert t.loc[key, "a"] == pytest.approx(a) and t.loc[key, "delta"] == pytest.approx(b - a)
        # The whole run holds the initial turn (|e| up to 25 deg): from 5 s on the spread is smaller.
        assert b < a and t.loc[key, "change"] == "better"
    assert cmp.summary["better"] == 2 and cmp.summary["matched"] == 2
    out = run_cli("compare", "whole", "settled", "--db", db, cwd=tmp_path)
    assert out.returncode == 0 and "2 better, 0 worse" in out.stdout
    missing = run_cli("compare", "whole", "nope", "--db", db, cwd=tmp_path)
    assert missing.returncode == 2 and "no campaign 'nope'" in missing.stderr


def test_score_with_replay_records_the_rerun(tmp_path: Path, campaign_dir: Path):
    log = str(campaign_dir / "case1.bag")
    db = str(tmp_path / "r.duckdb")
    r = run_cli("score", log, "--db", db, "--replay", "--workers", "0", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    w = run_cli(
        "score", log, "--db", db, "--replay", "--set", "planner.planning_distance_m=5", "--workers", "0", cwd=tmp_path
    )
    assert w.returncode == 0, w.stderr
    rows = db_rows(db, "SELECT * FROM runs ORDER BY scored_at")
    # Two settings, two config hashes, two rows of the same file.
    assert len(rows) == 2 and rows[0]["config_hash"] != rows[1]["config_hash"]
    assert rows[0]["replay_verdict"] == "IDENTICAL" and rows[1]["replay_verdict"] == "DIVERGED"
    assert rows[0]["rerun_alpha3_initial_deg"] == rows[0]["alpha3_initial_deg"]
    assert rows[1]["rerun_alpha3_initial_deg"] > rows[1]["alpha3_initial_deg"]
    bad = run_cli("score", log, "--db", db, "--set", "pid.kp=1", cwd=tmp_path)
    assert bad.returncode == 2 and "--set" in bad.stderr
