"""The Campaign page's numbers on a hand-made store (no log is scored): filter, counts, window, pair, names."""

from __future__ import annotations

import json
from datetime import datetime, timedelta
from typing import Any

import pytest
from streamlit.testing.v1 import AppTest

from uuvlab.campaign.store import ResultStore

from .conftest import APP

T0 = datetime(2026, 1, 5, 9, 0, 0)
DIGEST = "ab" * 32  # an upload's run key is <sha256>/name
FROM20 = {"kind": "from", "start_s": 20.0, "end_s": None, "band_deg": 2.0}
ARRIVAL = {"kind": "arrival", "start_s": None, "end_s": None, "band_deg": 2.0}


def _row(key: str, campaign: str, minute: int, window: dict[str, Any] | None = ARRIVAL, **values: Any) -> dict:
    """A ``runs`` row scored ``minute`` minutes after T0 with ``window`` (in its score_json)."""
    row: dict[str, Any] = {
        "campaign": campaign,
        "sha256": f"sha-{key}",
        "config_hash": "cfg1",
        "code_version": "0.0.test",
        "run_key": key,
        "path": f"/logs/{key}",
        "status": "ok",
        "passed": True,
        "std_deviation_deg": 1.0,
        "scored_at": T0 + timedelta(minutes=minute),
        "score_json": None if window is None else json.dumps({"settings": {"window": window}}),
    }
    row.update(values)
    return row


@pytest.fixture
def page(workspace_env) -> AppTest:
    """The Campaign page over a store of five campaigns; 'pool' shown from the database."""
    workspace_env.mkdir(parents=True)
    rows = [
        _row("x.bag", "aaa", 0),
        _row("y.bag", "bbb", 1),
        _row("01-left.bag", "pool", 10, FROM20, case_name="I", expected="pass"),
        # a run without case, expected or error: the empty fields must not hide it from the filter
        _row("13-bend.mcap", "pool", 10, case_name=None, expected=None, error=None, passed=False),
        _row(f"{DIGEST}/case-1.bag", "pool", 10, case_name="II", path=f"/ws/logs/{DIGEST}/case-1.bag"),
        _row("01-left.bag", "pool-again", 20, FROM20),
        _row("new.bag", "pool-again", 20),
        _row("lonely.bag", "zzz", 30),  # the most recent campaign, sharing no run
    ]
    with ResultStore(workspace_env / "uuvlab.duckdb") as store:
        for r in rows:
            store.write_run(r)
    at = AppTest.from_file(str(APP), default_timeout=60)
    at.run()
    at.switch_page("views/campaign.py").run()
    at.radio(key="camp_mode").set_value("A campaign already in the database").run()
    at.multiselect(key="camp_pick").set_value(["pool"]).run()
    assert not at.exception
    return at


def _board(at: AppTest) -> Any:
    board = next(d.value for d in at.dataframe if "result" in getattr(d.value, "columns", []))
    return getattr(board, "data", board)


def test_filter_finds_a_run_with_empty_fields(page: AppTest) -> None:
    page.text_input(key="camp_filter").set_value("bend").run()
    assert not page.exception
    assert list(_board(page)["run_key"]) == ["13-bend.mcap"]
    page.text_input(key="camp_filter").set_value("FROM T = 20").run()  # any shown column, the window too
    assert list(_board(page)["run_key"]) == ["01-left.bag"]
    page.text_input(key="camp_filter").set_value("").run()
    assert len(_board(page)) == 3


def test_upload_key_shows_the_name_and_the_digest_apart(page: AppTest) -> None:
    board = _board(page).set_index("run_key")
    assert sorted(board.index) == ["01-left.bag", "13-bend.mcap", "case-1.bag"]
    assert board.loc["case-1.bag", "digest"] == DIGEST and board.loc["01-left.bag", "digest"] == ""


def test_window_said_per_run_where_runs_differ(page: AppTest) -> None:
    captions = [c.value for c in page.caption]
    assert (
        "Evaluation windows differ by run: from first arrival within 2 deg (2 runs), from t = 20 s (1 run); "
        "the window column says each run's." in captions
    )
    board = _board(page).set_index("run_key")
    assert board.loc["01-left.bag", "window"] == "from t = 20 s"
    assert board.loc["13-bend.mcap", "window"] == "from first arrival within 2 deg"


def test_default_pair_is_the_two_latest_sharing_runs_and_counts_are_apart(page: AppTest) -> None:
    # zzz is newest but shares nothing; pool-again (20 min) and pool (10 min) share 01-left.bag.
    assert (page.selectbox(key="cmp_a").value, page.selectbox(key="cmp_b").value) == ("pool", "pool-again")
    text = "\n".join(m.value for m in page.markdown)
    # matched: 01-left (passed in both). Only in pool: 13-bend (failed), case-1 (passed). Only in pool-again: new.
    assert (
        "matched 1 runs: **0 better, 0 worse, 1 same**; mean 1.000 → 1.000; passed 1 → 1 of the 1 matched runs; "
        "not matched: 2 only in A (1 passed), 1 only in B (1 passed)" in text
    )
    cmp = next(d.value for d in page.dataframe if "change" in getattr(d.value, "columns", []))
    assert cmp.set_index("run_key").loc["case-1.bag", "digest"] == DIGEST
