"""D11, D15: ``uuvlab score`` counts what the store holds, keyed by run, and its exit status says so.

A folder of 12 logs with duplicates by content (the same bytes under two names)
must give 12 rows, a summary equal to the rows, a CSV of 12 rows; unscorable logs
exit non-zero on the first run and on the second; outputs that exist and ``--set``
values the controller refuses are usage errors before anything is scored; a
store written when runs were keyed by sha256 still opens.
"""

from __future__ import annotations

import csv
import re
import shutil
import subprocess
import sys
from pathlib import Path

import duckdb
import pytest

from tests.logs.paths import HOSTILE
from uuvlab.campaign import runner
from uuvlab.campaign.plan import plan_campaign
from uuvlab.campaign.store import ResultStore
from uuvlab.campaign.verdict import verdict
from uuvlab.logs import errors as log_errors

REPO = Path(__file__).resolve().parents[2]
GOOD = (REPO / "datasets" / "paper" / "case-1.bag", REPO / "datasets" / "pool-campaign" / "04-compass-10hz.mcap")
SUMMARY = re.compile(
    r"^(\d+) runs: (\d+) passed, (\d+) failed, \d+ not evaluated, (\d+) could not be scored \((\d+) scored now, (\d+) al"
)


def score(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "uuvlab.cli", "score", *args, "--workers", "0", "--quiet"],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )


def rows(db: Path) -> list[dict]:
    con = duckdb.connect(str(db), read_only=True)
    try:
        cur = con.execute("SELECT * FROM runs ORDER BY run_key")
        names = [d[0] for d in cur.description]
        return [dict(zip(names, r)) for r in cur.fetchall()]
    finally:
        con.close()


def summary(stdout: str) -> tuple[int, ...]:
    found = [SUMMARY.match(line) for line in stdout.splitlines()]
    hits = [m for m in found if m]
    assert len(hits) == 1, stdout
    return tuple(int(g) for g in hits[0].groups())


def _unscorable(folder: Path, n: int) -> list[Path]:
    out = []
    for i in range(n):
        p = folder / f"bad-{i}.bag"
        p.write_bytes(b"#ROSBAG V2.0\n" + bytes([i]) * 300)
        out.append(p)
    return out


@pytest.fixture()
def twelve(tmp_path: Path) -> Path:
    """4 good logs (2 files, each under two names) and 8 unscorable ones (4, each twice)."""
    folder = tmp_path / "twelve"
    (folder / "copies").mkdir(parents=True)
    for src in GOOD:
        shutil.copy(src, folder / src.name)
        shutil.copy(src, folder / "copies" / src.name)
    for bad in _unscorable(folder, 4):
        shutil.copy(bad, folder / "copies" / bad.name)
    return folder


def test_duplicates_by_content_are_separate_runs_and_the_summary_equals_the_rows(tmp_path: Path, twelve: Path):
    db = tmp_path / "s.duckdb"
    r = score(str(twelve), "--db", str(db), "--csv", str(tmp_path / "s.csv"), cwd=tmp_path)
    stored = rows(db)
    assert len(stored) == 12 and len({x["run_key"] for x in stored}) == 12
    assert len({x["sha256"] for x in stored}) == 6  # the copies share their bytes, not their row
    with open(tmp_path / "s.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert sorted(t["run_key"] for t in table) == [x["run_key"] for x in stored]
    results = [verdict(x["status"], x["passed"]) for x in stored]
    n, passed, failed, errors, now, before = summary(r.stdout)
    assert (n, passed, failed, errors) == (12, results.count("PASS"), results.count("FAIL"), results.count("ERROR"))
    assert (errors, now, before) == (8, 12, 0)
    assert r.returncode == 1, r.stderr
    for x in stored:
        if x["status"] == "error":
            assert issubclass(getattr(log_errors, x["error_class"]), log_errors.LogError)
            assert "\n" not in x["error"] and not x["error"].startswith(x["error_class"] + ":")


def test_unscorable_logs_exit_non_zero_every_time(tmp_path: Path):
    folder = tmp_path / "bad"
    folder.mkdir()
    _unscorable(folder, 5)
    db = tmp_path / "b.duckdb"
    first = score(str(folder), "--db", str(db), cwd=tmp_path)
    assert first.returncode == 1 and summary(first.stdout) == (5, 0, 0, 5, 5, 0), first.stdout
    again = score(str(folder), "--db", str(db), cwd=tmp_path)
    assert again.returncode == 1 and summary(again.stdout) == (5, 0, 0, 5, 0, 5), again.stdout
    assert [x["status"] for x in rows(db)] == ["error"] * 5


def test_a_good_campaign_still_exits_zero_and_skips(tmp_path: Path):
    db = tmp_path / "g.duckdb"
    first = score(str(GOOD[0]), "--db", str(db), cwd=tmp_path)
    again = score(str(GOOD[0]), "--db", str(db), cwd=tmp_path)
    assert first.returncode == again.returncode == 0, first.stderr + again.stderr
    assert summary(again.stdout) == (1, 1, 0, 0, 0, 1)


@pytest.mark.parametrize("option", ["--csv", "--html"])
def test_an_existing_output_is_refused_before_scoring(tmp_path: Path, option: str):
    out = tmp_path / "exists.out"
    out.write_text("keep me")
    db = tmp_path / "o.duckdb"
    r = score(str(GOOD[0]), "--db", str(db), option, str(out), cwd=tmp_path)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "exists already" in r.stderr and r.stdout == ""
    assert not db.exists() and out.read_text() == "keep me"
    missing = score(str(GOOD[0]), "--db", str(db), option, str(tmp_path / "no" / "x.out"), cwd=tmp_path)
    assert missing.returncode == 2 and "does not exist" in missing.stderr and not db.exists()


@pytest.mark.parametrize("setting", ["pid.kp=abc", "nosuch.key=1", "pid.kp=" + "[" * 5000])
def test_a_set_the_controller_refuses_is_a_usage_error_before_scoring(tmp_path: Path, setting: str):
    db = tmp_path / "r.duckdb"
    r = score(str(GOOD[0]), "--db", str(db), "--replay", "--set", setting, cwd=tmp_path)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "--set" in r.stderr and "Traceback" not in r.stderr and not db.exists()


def test_a_deeply_nested_campaign_toml_is_one_line(tmp_path: Path):
    folder = tmp_path / "deep"
    folder.mkdir()
    shutil.copy(GOOD[0], folder / "a.bag")
    (folder / "campaign.toml").write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")
    r = score(str(folder), "--db", str(tmp_path / "d.duckdb"), cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [r.stderr.strip()], r.stderr
    assert "campaign.toml" in r.stderr and "nested too deeply" in r.stderr


def test_an_internal_error_is_stored_as_a_message_and_a_class(monkeypatch: pytest.MonkeyPatch):
    import uuvlab.metrics.score as score_mod

    def broken(*args: object, **kwargs: object) -> None:
        raise TypeError("'int' object is not iterable")

    monkeypatch.setattr(score_mod, "score_run", broken)
    (task,) = plan_campaign([str(GOOD[0])], "x", cache=False)
    res = runner.score_task(task)
    assert res["status"] == "error" and res["row"]["error_class"] == "TypeError"
    assert "internal error" in res["row"]["error"] and "not iterable" not in res["row"]["error"]


def test_logs_of_two_folders_with_one_relative_name_are_two_runs(tmp_path: Path):
    for d in ("a", "b"):
        (tmp_path / d).mkdir()
        shutil.copy(GOOD[0], tmp_path / d / "x.bag")
    tasks = plan_campaign([str(tmp_path / "a"), str(tmp_path / "b")], "two")
    assert len({t.run_key for t in tasks}) == 2


_OLD_RUNS = (
    "CREATE TABLE runs (campaign VARCHAR NOT NULL, sha256 VARCHAR NOT NULL, config_hash VARCHAR NOT NULL, "
    "code_version VARCHAR NOT NULL, run_key VARCHAR, path VARCHAR, status VARCHAR NOT NULL, error VARCHAR, "
    "std_deviation_deg DOUBLE, scored_at TIMESTAMP, PRIMARY KEY (campaign, sha256, config_hash, code_version))"
)
_OLD_ISSUES = (
    "CREATE TABLE issues (campaign VARCHAR, sha256 VARCHAR, config_hash VARCHAR, code_version VARCHAR, "
    "code VARCHAR, message VARCHAR, topic VARCHAR)"
)


def test_a_store_keyed_by_sha256_is_migrated(tmp_path: Path):
    db = tmp_path / "old.duckdb"
    con = duckdb.connect(str(db))
    con.execute(_OLD_RUNS)
    con.execute(_OLD_ISSUES)
    con.execute("INSERT INTO runs VALUES ('A', 's1', 'c', 'v', 'a.bag', '/x/a.bag', 'ok', NULL, 0.5, now())")
    con.execute("INSERT INTO runs VALUES ('A', 's2', 'c', 'v', NULL, '/x/b.bag', 'error', 'TypeError: x', NULL, now())")
    con.execute("INSERT INTO issues VALUES ('A', 's1', 'c', 'v', 'gap', '2 s without compass', '/compass/heading')")
    con.close()
    with ResultStore(db) as store:
        assert store.stored_sha256s("A", "c", "v") == {"a.bag": "s1", "/x/b.bag": "s2"}
        issues = store.issues("A")
        assert issues["run_key"].tolist() == ["a.bag"]
        # The same bytes under another key are now another row.
        store.write_run({"campaign": "A", "run_key": "copy/a.bag", "sha256": "s1", "config_hash": "c",
                         "code_version": "v", "status": "ok"})  # fmt: skip
        assert sorted(store.runs("A")["run_key"]) == ["/x/b.bag", "a.bag", "copy/a.bag"]
    with ResultStore(db) as store:  # opened again: already migrated, nothing lost
        assert len(store.runs("A")) == 3
    with ResultStore(db, read_only=True) as store:
        assert len(store.runs("A")) == 3


def test_the_hostile_set_scored_as_a_campaign_gives_messages_not_python_text(tmp_path: Path):
    from tests.logs.hostile.bounded import cli_bounded

    db = tmp_path / "h.duckdb"
    # The first two rounds' reproducers; turn3's (campaign.toml files naming /dev/zero, /etc/passwd)
    # are each tested by their H-number (tests/logs/hostile/test_turn3.py, test_hostile_turn3.py).
    folder = shutil.copytree(HOSTILE, tmp_path / "hostile", ignore=shutil.ignore_patterns("turn3"))
    done = cli_bounded(["score", str(folder), "--db", str(db), "--workers", "0", "--quiet"], timeout_s=600)
    assert done.returncode in (0, 1) and "Traceback" not in done.stderr, done.stderr[-3000:]
    stored = rows(db)
    n, passed, failed, errors, *_ = summary(done.stdout)
    not_evaluated = int(re.search(r"(\d+) not evaluated", done.stdout).group(1))  # type: ignore[union-attr]
    assert n == len(stored) and passed + failed + not_evaluated + errors == n
    assert (done.returncode == 1) == (errors > 0)
    for x in stored:
        if x["status"] == "error":
            assert issubclass(getattr(log_errors, x["error_class"]), log_errors.LogError), x
            assert "internal error" not in x["error"] and "\n" not in x["error"]
