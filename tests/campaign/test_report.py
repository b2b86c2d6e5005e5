"""CSV and HTML reports from ``runs`` rows read back from a real store."""

from __future__ import annotations

import csv
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest

from uuvlab.campaign.errors import StoreError
from uuvlab.campaign.report import CSV_LEAD, CSV_TAIL, csv_frame, html_report, write_atomic, write_csv
from uuvlab.campaign.store import ResultStore
from uuvlab.logs.errors import OutputExistsError
from uuvlab.metrics.catalog import FIGURE_NAMES

from .rows import run_row


@pytest.fixture()
def runs(tmp_path: Path) -> Iterator[pd.DataFrame]:
    with ResultStore(tmp_path / "r.duckdb") as store:
        store.write_run(
            run_row("a<1>.bag", expected="pass", std_deviation_deg=1.23456, within_5deg_share=0.8, case_name="I")
        )
        store.write_run(
            run_row("b.bag", expected="pass", passed=False, std_deviation_deg=4.0, failures=["std deviation 4 > 3"])
        )
        store.write_run(run_row("c.bag", expected="fail", status="error", error="bad bag", passed=None))
        store.write_run(run_row("d.bag", passed=False))
        yield store.runs("A")


def test_csv_columns_and_as_expected(runs: pd.DataFrame) -> None:
    frame = csv_frame(runs)
    cols = list(frame.columns)
    lead = list(CSV_LEAD)
    lead.insert(lead.index("passed") + 1, "as_expected")
    assert cols[: len(lead)] == lead
    assert cols[-len(CSV_TAIL) :] == list(CSV_TAIL)
    assert set(FIGURE_NAMES) <= set(cols) and len(cols) == len(set(cols))
    # a: expected pass, passed; b: expected pass, failed; c: an error is no result; d: nothing expected.
    assert frame["as_expected"].tolist() == [True, False, None, None]
    # Columns the rows lack are there, empty.
    assert csv_frame(runs.drop(columns=["expected"]))["as_expected"].tolist() == [None] * 4
    assert csv_frame(runs.iloc[0:0]).empty


def test_write_csv_reads_back_and_is_never_overwritten_silently(runs: pd.DataFrame, tmp_path: Path) -> None:
    (tmp_path / "out").mkdir()
    out = tmp_path / "out" / "score.csv"
    write_csv(runs, out)
    with open(out, newline="") as fh:
        table = list(csv.DictReader(fh))
    assert [r["run_key"] for r in table] == ["a<1>.bag", "b.bag", "c.bag", "d.bag"]
    assert float(table[0]["std_deviation_deg"]) == 1.23456 and table[0]["as_expected"] == "True"
    assert table[2]["status"] == "error" and table[2]["std_deviation_deg"] == ""
    with pytest.raises(OutputExistsError, match="exists already"):
        write_csv(runs, out)
    write_csv(runs.iloc[:1], out, overwrite=True)
    assert len(out.read_text().splitlines()) == 2
    assert [p.name for p in out.parent.iterdir()] == ["score.csv"]  # no temporary file left


def test_write_atomic_into_a_missing_folder(tmp_path: Path) -> None:
    with pytest.raises(StoreError, match="does not exist"):
        write_atomic(tmp_path / "nope" / "x.csv", "text")


def test_html_scoreboard(runs: pd.DataFrame) -> None:
    page = html_report(runs, "board <1>", ["window: whole"])
    assert page.startswith("<!DOCTYPE html>") and "<script" not in page
    assert "<title>board &lt;1&gt;</title>" in page and '<p class="note">window: whole</p>' in page
    assert "4 runs: <b>1 passed</b>, 2 failed, 0 not evaluated, 1 could not be scored." in page
    assert page.count('<td class="pass">PASS</td>') == 1
    assert page.count('<td class="fail">FAIL</td>') == 2
    assert page.count('<td class="error">ERROR</td>') == 1
    row_a, row_b, row_c, row_d = page.split("<tr>")[2:]
    # The run key is escaped; 1.23456 with three decimals; 0.8 as a percentage; a missing figure is a dash.
    assert "a&lt;1&gt;.bag" in row_a and "<td>1.235</td>" in row_a and "<td>80.0 %</td>" in row_a
    assert "<td>&ndash;</td>" in row_a
    # result, expected, as expected
    assert '<td class="pass">PASS</td><td>pass</td><td>yes</td>' in row_a
    assert '<td class="fail">FAIL</td><td>pass</td><td><b>no</b></td>' in row_b
    assert '<td class="error">ERROR</td><td>fail</td><td></td>' in row_c
    # A NULL text (no case, nothing expected) is an empty cell, not "nan".
    assert (
        '<td class="l">I</td>' in row_a and '<td class="l"></td><td class="fail">FAIL</td><td></td><td></td>' in row_d
    )
    # why: the failures of a failed run, the error of an unscored one
    assert "std deviation 4 &gt; 3" in row_b and "bad bag" in row_c
