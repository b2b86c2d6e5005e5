"""compare_campaigns on two tiny hand-made campaigns (deltas and counts worked out by hand)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest

from uuvlab.campaign.compare import compare_campaigns, unmatched_text
from uuvlab.campaign.errors import StoreError
from uuvlab.campaign.store import ResultStore
from uuvlab.metrics.errors import SettingsError

from .rows import run_row


@pytest.fixture()
def store(tmp_path: Path) -> Iterator[ResultStore]:
    s = ResultStore(tmp_path / "c.duckdb")
    rows = [
        # A: a.bag was scored twice; the later row (std 2.0) is the one compared.
        run_row("a.bag", "A", minute=0, std_deviation_deg=9.0, mean_deviation_deg=0.0, within_5deg_share=0.1),
        run_row("a.bag", "A", minute=5, sha256="a2", std_deviation_deg=2.0, mean_deviation_deg=-1.5,
                within_5deg_share=0.8),
        run_row("b.bag", "A", std_deviation_deg=1.0),
        run_row("c.bag", "A", std_deviation_deg=3.5, passed=False),
        run_row("d.bag", "A", std_deviation_deg=1.0),
        run_row("e.bag", "A", status="error", error="unreadable", passed=None),
        run_row("a.bag", "B", std_deviation_deg=1.5, mean_deviation_deg=1.0, within_5deg_share=0.9),
        run_row("b.bag", "B", std_deviation_deg=1.0),
        run_row("c.bag", "B", std_deviation_deg=4.0, passed=False),
        run_row("e.bag", "B", std_deviation_deg=2.0),
        run_row("f.bag", "B", std_deviation_deg=0.5),
    ]  # fmt: skip
    for row in rows:
        s.write_run(row)
    yield s
    s.close()


def test_per_run_deltas_and_changes(store: ResultStore) -> None:
    cmp = compare_campaigns(store, "A", "B")
    t = cmp.table.set_index("run_key")
    assert t.index.tolist() == ["a.bag", "b.bag", "c.bag", "d.bag", "e.bag", "f.bag"]
    # std: lower is better. a: 2.0 -> 1.5 (-0.5, better); b: 1.0 -> 1.0 (same); c: 3.5 -> 4.0 (+0.5, worse).
    assert t.loc["a.bag", ["a", "b", "delta", "change"]].tolist() == [2.0, 1.5, -0.5, "better"]
    assert t.loc["b.bag", ["delta", "change"]].tolist() == [0.0, "same"]
    assert t.loc["c.bag", ["delta", "change"]].tolist() == [0.5, "worse"]
    assert t.loc["d.bag", "change"] == "only in A" and t.loc["f.bag", "change"] == "only in B"
    # e.bag failed in A: there is no A figure to compare with.
    assert t.loc["e.bag", "change"] == "not comparable" and pd.isna(t.loc["e.bag", "a"])
    assert t.loc["e.bag", "b"] == 2.0 and pd.isna(t.loc["e.bag", "delta"])
    # The pass flags: None where the campaign has no result for the run.
    assert t["passed_a"].tolist() == [True, True, False, True, None, None]
    assert t["passed_b"].tolist() == [True, True, False, None, True, True]


def test_summary(store: ResultStore) -> None:
    s = compare_campaigns(store, "A", "B").summary
    # Means over the three matched runs: A (2 + 1 + 3.5) / 3, B (1.5 + 1 + 4) / 3: both 6.5 / 3.
    assert s["mean_a"] == pytest.approx(6.5 / 3) and s["mean_b"] == pytest.approx(6.5 / 3)
    assert {k: s[k] for k in ("runs_a", "runs_b", "matched", "better", "worse", "same")} == {
        "runs_a": 5,
        "runs_b": 5,
        "matched": 3,
        "better": 1,
        "worse": 1,
        "same": 1,
    }
    assert (s["passed_a"], s["passed_b"]) == (3, 4)


def test_direction_of_better_depends_on_the_metric(store: ResultStore) -> None:
    # mean deviation: nearer zero is better. a: -1.5 -> 1.0, |1.0| < |-1.5|: better, delta +2.5.
    mean = compare_campaigns(store, "A", "B", metric="mean_deviation_deg").table.set_index("run_key")
    assert mean.loc["a.bag", "delta"] == pytest.approx(2.5) and mean.loc["a.bag", "change"] == "better"
    # A share within 5 deg: higher is better. a: 0.8 -> 0.9: better.
    share = compare_campaigns(store, "A", "B", metric="within_5deg_share").table.set_index("run_key")
    assert share.loc["a.bag", "delta"] == pytest.approx(0.1) and share.loc["a.bag", "change"] == "better"
    # Reversed, the same runs are worse.
    back = compare_campaigns(store, "B", "A", metric="within_5deg_share").table.set_index("run_key")
    assert back.loc["a.bag", "change"] == "worse"


def test_bad_metric_or_campaign(store: ResultStore) -> None:
    with pytest.raises(SettingsError, match="cannot rank by 'passed'"):
        compare_campaigns(store, "A", "B", metric="passed")
    with pytest.raises(StoreError, match="no campaign 'C' \\(known: A, B\\)"):
        compare_campaigns(store, "A", "C")


def test_pass_counts_of_matched_and_unmatched_runs_apart(store: ResultStore) -> None:
    # Matched (better/worse/same): a, b, c. A passes a, b (c failed); B passes a, b (c failed).
    # Only in A: d (passed). Only in B: f (passed). e: in both, no A figure (not comparable).
    s = compare_campaigns(store, "A", "B").summary
    assert {k: s[k] for k in ("matched_passed_a", "matched_passed_b", "only_a", "only_b")} == {
        "matched_passed_a": 2,
        "matched_passed_b": 2,
        "only_a": 1,
        "only_b": 1,
    }
    assert (s["only_a_passed"], s["only_b_passed"], s["not_comparable"]) == (1, 1, 1)
    assert unmatched_text(s) == (
        "passed 2 -> 2 of the 3 matched runs; not matched: 1 only in A (1 passed), 1 only in B (1 passed), "
        "1 in both without a figure to compare"
    )
