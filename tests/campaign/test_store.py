"""ResultStore: rows written to a DuckDB file and read back, one transaction per run."""

from __future__ import annotations

import math
from pathlib import Path

import duckdb
import pandas as pd
import pytest

from uuvlab.campaign.errors import StoreError
from uuvlab.campaign.store import DEFAULT_DB, ResultStore, latest_per_run

from .rows import T0, run_row


def test_written_rows_and_issues_read_back(tmp_path: Path) -> None:
    db = tmp_path / "r.duckdb"
    with ResultStore(db) as store:
        store.write_run(
            run_row("a.bag", std_deviation_deg=1.25, failures=["std too high"], window_samples=7),
            [{"code": "gap", "message": "2 s without compass", "topic": "/compass/heading"}],
        )
        store.write_run(run_row("b.bag", status="error", error="cannot read", passed=None))
    with ResultStore(db, read_only=True) as store:
        runs = store.runs("A")
        issues = store.issues("A")
        assert store.campaigns() == ["A"]
    assert runs["run_key"].tolist() == ["a.bag", "b.bag"]
    a = runs.iloc[0]
    assert a["std_deviation_deg"] == 1.25 and a["window_samples"] == 7 and bool(a["passed"]) is True
    assert a["failures"] == '["std too high"]'  # lists are stored as JSON text
    assert a["scored_at"] == pd.Timestamp(T0)
    b = runs.iloc[1]
    assert b["status"] == "error" and b["error"] == "cannot read" and pd.isna(b["passed"])
    assert math.isnan(b["std_deviation_deg"])  # a figure never written is NULL
    assert issues[["sha256", "code", "message", "topic"]].values.tolist() == [
        ["sha-a.bag", "gap", "2 s without compass", "/compass/heading"]
    ]


def test_same_key_replaces_the_row_and_its_issues(tmp_path: Path) -> None:
    with ResultStore(tmp_path / "r.duckdb") as store:
        store.write_run(run_row("a.bag", std_deviation_deg=2.0), [{"code": "old", "message": "x"}])
        store.write_run(run_row("a.bag", std_deviation_deg=1.0), [])
        # Another settings hash is another row of the same file.
        store.write_run(run_row("a.bag", config_hash="cfg2", std_deviation_deg=3.0))
        runs = store.runs()
        assert sorted(zip(runs["config_hash"], runs["std_deviation_deg"])) == [("cfg1", 1.0), ("cfg2", 3.0)]
        assert store.issues().empty
        assert store.stored_sha256s("A", "cfg1", "0.0.test") == {"a.bag": "sha-a.bag"}
        assert store.stored_sha256s("A", "cfg1", "other-version") == {}


def test_row_without_a_key_is_refused_and_nothing_is_written(tmp_path: Path) -> None:
    with ResultStore(tmp_path / "r.duckdb") as store:
        with pytest.raises(StoreError, match="run row without 'sha256'"):
            store.write_run(run_row("a.bag", sha256=""))
        # A failure inside the transaction (an issue that is not a mapping) rolls the run back.
        with pytest.raises(AttributeError):
            store.write_run(run_row("b.bag"), ["not a mapping"])  # type: ignore[list-item]  # a wrong issue on purpose, to fail mid-transaction
        assert store.runs().empty and store.issues().empty


def test_open_errors_name_the_file(tmp_path: Path) -> None:
    with pytest.raises(StoreError, match="no such results database"):
        ResultStore(tmp_path / "missing.duckdb", read_only=True)
    (tmp_path / "junk.duckdb").write_text("not a database")
    with pytest.raises(StoreError, match="junk.duckdb: not a DuckDB database"):
        ResultStore(tmp_path / "junk.duckdb")
    store = ResultStore(tmp_path / "r.duckdb")
    store.close()
    store.close()  # idempotent
    with pytest.raises(StoreError, match="is closed"):
        store.runs()
    assert DEFAULT_DB == "uuvlab.duckdb"


def test_an_older_database_gains_the_newer_columns(tmp_path: Path) -> None:
    db = tmp_path / "old.duckdb"
    con = duckdb.connect(str(db))
    con.execute(
        "CREATE TABLE runs (campaign VARCHAR NOT NULL, sha256 VARCHAR NOT NULL, config_hash VARCHAR NOT NULL, "
        "code_version VARCHAR NOT NULL, run_key VARCHAR, status VARCHAR NOT NULL, std_deviation_deg DOUBLE)"
    )
    con.execute("INSERT INTO runs VALUES ('A', 's1', 'c', 'v', 'old.bag', 'ok', 0.5)")
    con.close()
    with ResultStore(db) as store:
        store.write_run(run_row("new.bag", rms_deviation_deg=0.75))
        runs = store.runs("A").set_index("run_key")
    assert runs.loc["old.bag", "std_deviation_deg"] == 0.5 and pd.isna(runs.loc["old.bag", "rms_deviation_deg"])
    assert runs.loc["new.bag", "rms_deviation_deg"] == 0.75


def test_latest_per_run_keeps_the_row_scored_last() -> None:
    runs = pd.DataFrame(
        [run_row("b.bag", minute=5, std_deviation_deg=2.0), run_row("a.bag", minute=9, std_deviation_deg=1.0)]
        + [run_row("b.bag", minute=1, std_deviation_deg=9.0), run_row("a.bag", minute=2, std_deviation_deg=8.0)]
    )
    latest = latest_per_run(runs)
    assert latest["run_key"].tolist() == ["a.bag", "b.bag"]
    assert latest["std_deviation_deg"].tolist() == [1.0, 2.0]
    assert latest.index.tolist() == [0, 1]
    assert latest_per_run(runs.iloc[0:0]).empty
