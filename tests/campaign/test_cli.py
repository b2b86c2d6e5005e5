"""The ``score`` / ``compare`` verbs' own pieces: the Table 6 printout, --set parsing, progress lines."""

from __future__ import annotations

import argparse
import io
import math
from pathlib import Path

import pandas as pd
import pytest

from uuvlab.campaign.cli import _cmd_compare, _parse_overrides, _progress_line, print_table6
from uuvlab.campaign.store import ResultStore
from uuvlab.errors import UsageError
from uuvlab.metrics.windows import window_lines

from .rows import run_row


def _runs() -> pd.DataFrame:
    rows = [
        ("a.bag", "I", "ok", True, "pass", None, 10.0414773, 1.02771, 1.82664, 3.45),
        ("b.bag", math.nan, "ok", False, "pass", None, 5.0, -0.5, 3.9876, None),
        ("c.bag", "III", "ok", False, "fail", None, 6.0, 0.0, 4.0, 12.0),
        ("d.bag", None, "error", None, "pass", "cannot read d.bag", None, None, None, None),
        ("e.BIN", None, "not_evaluated", None, None, None, None, None, None, None),
    ]
    cols = ["run_key", "case_name", "status", "passed", "expected", "error"]
    cols += ["max_abs_deviation_deg", "mean_deviation_deg", "std_deviation_deg", "settling_time_s"]
    frame = pd.DataFrame(rows, columns=cols)
    frame["failures"] = [None, '["std deviation (deg) 3.988 > 3"]', '["std deviation (deg) 4.000 > 3"]', None, None]
    frame["not_evaluated_reason"] = [None, None, None, None, "no heading controller engaged anywhere in the log"]
    return frame


def test_table6_printout() -> None:
    out = io.StringIO()
    print_table6(_runs(), out)
    lines = out.getvalue().splitlines()
    assert lines[0].split() == [
        "run",
        "case",
        "max|e|",
        "deg",
        "mean",
        "e",
        "deg",
        "std",
        "e",
        "deg",
        "settle",
        "s",
        "result",
    ]
    assert set(lines[1]) == {"-"} and len(lines[1]) == len(lines[0])
    # Three decimals for the figures, one for the settling time, "-" where there is none.
    assert lines[2].split() == ["a.bag", "I", "10.041", "1.028", "1.827", "3.5", "PASS"]
    # every FAIL and NOT EVALUATED says why, as text
    assert lines[3].split()[:8] == ["b.bag", "5.000", "-0.500", "3.988", "-", "FAIL", "(expected", "pass):"]
    assert lines[3].endswith("FAIL (expected pass): std deviation (deg) 3.988 > 3")
    assert lines[4].split()[:7] == ["c.bag", "III", "6.000", "0.000", "4.000", "12.0", "FAIL:"]  # expected to fail
    assert lines[5].split()[-4:] == ["ERROR:", "cannot", "read", "d.bag"]
    assert lines[5].split()[1:5] == ["-", "-", "-", "-"]
    assert lines[6].split()[1:5] == ["-", "-", "-", "-"]
    assert lines[6].endswith("NOT EVALUATED: no heading controller engaged anywhere in the log")


def test_progress_lines() -> None:
    out = io.StringIO()
    _progress_line({"status": "ok", "row": {"path": "a.bag", "passed": True, "std_deviation_deg": 1.23456}}, out)
    _progress_line({"status": "ok", "row": {"path": "b.bag", "passed": False, "std_deviation_deg": None}}, out)
    _progress_line({"status": "error", "row": {"path": "c.bag", "error": "bad"}}, out)
    _progress_line({"status": "skipped", "row": {"path": "d.bag"}}, out)
    assert out.getvalue().splitlines() == [
        "scored  a.bag: std 1.235 deg PASS",
        "scored  b.bag: std - deg FAIL",
        "error   c.bag: bad",
        "skipped d.bag (already scored)",
    ]


def test_set_overrides() -> None:
    got = _parse_overrides(["pid.kp=0.6", " planner.rule =paper", "limits=[1, 2]", "x="])
    assert got == (("pid.kp", 0.6), ("planner.rule", "paper"), ("limits", [1, 2]), ("x", ""))
    for bad in ("pid.kp", "=3"):
        with pytest.raises(UsageError, match="--set expects KEY=VALUE"):
            _parse_overrides([bad])


def test_window_said_once_or_per_run() -> None:
    same = {"a.bag": "from first arrival within 2 deg", "b.bag": "from first arrival within 2 deg"}
    assert window_lines(same) == ("from first arrival within 2 deg", [])
    pool = {"p/01.bag": "from t = 20 s", "p/02.bag": "from t = 20 s", "paper/case-1.bag": "whole run"}
    assert window_lines(pool) == (
        "windows differ by run: from t = 20 s (2 runs), whole run (1 run)",
        ["  window from t = 20 s: p/01.bag, p/02.bag", "  window whole run: paper/case-1.bag"],
    )


def test_compare_printout_counts_unmatched_apart_and_names_uploads(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    digest = "cd" * 32
    db = tmp_path / "c.duckdb"
    with ResultStore(db) as store:
        for row in (
            run_row("a.bag", "A", std_deviation_deg=1.0),
            run_row(f"{digest}/up.bag", "A", std_deviation_deg=2.0, passed=False),
            run_row("a.bag", "B", std_deviation_deg=0.5),
            run_row("b.bag", "B", std_deviation_deg=1.0),
            run_row("c.bag", "B", std_deviation_deg=1.0, passed=False),
        ):
            store.write_run(row)
    args = argparse.Namespace(db=str(db), campaign_a="A", campaign_b="B", metric="std_deviation_deg", csv=None)
    assert _cmd_compare(args) == 0
    lines = capsys.readouterr().out.splitlines()
    up = next(line for line in lines if line.startswith("up.bag"))
    assert up.split()[-1] == digest[:12] and "only in A" in up
    # a.bag: matched, passed in both; A alone: the upload (failed); B alone: b (passed), c (failed).
    assert lines[-1] == (
        "matched 1 of 2 (A) / 3 (B) runs: 1 better, 0 worse, 0 same; mean 1.000 -> 0.500; "
        "passed 1 -> 1 of the 1 matched runs; not matched: 1 only in A (0 passed), 2 only in B (1 passed)"
    )


def test_the_workers_help_says_the_in_process_threshold() -> None:
    import argparse

    from uuvlab.campaign.runner import IN_PROCESS_MAX_RUNS
    from uuvlab.cli import build_parser

    (verbs,) = [a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)]
    (workers,) = [a for a in verbs.choices["score"]._actions if a.dest == "workers"]
    assert f"in-process for up to {IN_PROCESS_MAX_RUNS} runs" in (workers.help or "")
