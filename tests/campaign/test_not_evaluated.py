"""NOT EVALUATED through the campaign: the store, the CLI table, the HTML scoreboard, JUnit (issue 23).

The real ArduSub log small.BIN was flown in MANUAL: ``uuvlab score`` says NOT EVALUATED with the
reason, exits 0 (a result, not an error) and prints nothing on stderr; a handmade ALT_HOLD log with
``--window interval:5:5`` (one reading, H8 of issue 26) is NOT EVALUATED too.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from xml.etree import ElementTree as ET

import pandas as pd

from tests.logs.paths import DATA, REPO
from tests.logs.test_ardupilot_files import heading_hold_bin
from uuvlab.campaign.report import html_report, junit_report
from uuvlab.campaign.store import ResultStore
from uuvlab.campaign.verdict import NOT_EVALUATED, verdict

from .rows import run_row

BIN = DATA / "ardusub" / "small.BIN"
MANUAL_REASON = (
    "no heading controller engaged anywhere in the log: MANUAL (the pilot's sticks go straight to the motors)"
)


def _uuvlab(*argv: str) -> subprocess.CompletedProcess[str]:
    code = "import sys; from uuvlab.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, cwd=REPO, timeout=600)


def test_score_of_small_bin_is_not_evaluated_with_its_reason(tmp_path: Path) -> None:
    db, junit, page = tmp_path / "r.duckdb", tmp_path / "j.xml", tmp_path / "board.html"
    # the default workers: one file is scored in this process (no pool start)
    done = _uuvlab("score", str(BIN), "--db", str(db), "--junit", str(junit), "--html", str(page), "--no-cache")
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stderr == ""
    row = next(line for line in done.stdout.splitlines() if line.startswith("small.BIN "))
    assert row.split()[1:5] == ["-", "-", "-", "-"]  # no Table 6, no settling time beside NOT EVALUATED
    assert f"NOT EVALUATED: {MANUAL_REASON} 0.1-23.7 s" in row
    assert "1 runs: 0 passed, 0 failed, 1 not evaluated, 0 could not be scored" in done.stdout
    with ResultStore(db, read_only=True) as store:
        (stored,) = store.runs().to_dict("records")
    assert stored["status"] == "not_evaluated" and pd.isna(stored["passed"]) and not stored["evaluated"]
    assert verdict(stored["status"], stored["passed"]) == NOT_EVALUATED
    case = ET.parse(junit).getroot().find("testsuite/testcase")
    assert case is not None and case.find("failure") is None and case.find("error") is None
    skipped = case.find("skipped")
    assert skipped is not None and skipped.get("message", "").startswith(MANUAL_REASON)
    text = page.read_text()
    assert '<td class="not-evaluated">NOT EVALUATED</td>' in text and "the pilot&#x27;s sticks go straight" in text


def test_a_one_reading_window_is_not_evaluated_on_the_command_line(tmp_path: Path) -> None:
    """H8 of issue 26: one reading gave PASS with std 0."""
    log = heading_hold_bin(tmp_path / "hold.BIN")  # ALT_HOLD: engaged; readings 1 ms + k * 100 ms in
    db = tmp_path / "r.duckdb"
    done = _uuvlab("score", str(log), "--db", str(db), "--window", "interval:1:1.05", "--no-cache", "--workers", "0")
    assert done.returncode == 0 and done.stderr == "", done.stdout + done.stderr
    assert "NOT EVALUATED: the window holds 1 reading over 0 s: Table 6 needs at least 10 readings over 1 s" in (
        done.stdout
    )
    assert "PASS" not in done.stdout


def _board(tmp_path: Path) -> pd.DataFrame:
    long_key = "a-very-long-folder-name-of-a-campaign/" * 3 + "run-with-a-long-name.bag"
    rows = [
        run_row(long_key, passed=False, std_deviation_deg=3.987, failures=["std deviation (deg) 3.987 > 3"]),
        run_row("manual.BIN", status="not_evaluated", passed=None, not_evaluated_reason=MANUAL_REASON + " 0.1-23.7 s"),
        run_row("ok.bag", std_deviation_deg=1.0),
    ]
    with ResultStore(tmp_path / "b.duckdb") as store:
        for row in rows:
            store.write_run(row)
        return store.runs("A")


def test_the_scoreboard_says_why_in_words_and_wraps_long_cells(tmp_path: Path) -> None:
    page = html_report(_board(tmp_path), "board")
    assert '["std deviation' not in page  # not the stored JSON list
    assert '<td class="l">std deviation (deg) 3.987 &gt; 3</td>' in page
    assert "1 passed</b>, 1 failed, 1 not evaluated, 0 could not be scored." in page
    # the layout that keeps it inside 1280 px: fixed columns over the body's width, long text wrapped
    assert "table-layout:fixed;width:100%" in page and "overflow-wrap:anywhere" in page and "max-width:1232px" in page


def test_junit_marks_not_evaluated_skipped_and_failures_failed(tmp_path: Path) -> None:
    root = ET.fromstring(junit_report(_board(tmp_path), "s"))
    assert (root.get("tests"), root.get("failures"), root.get("skipped"), root.get("errors")) == ("3", "1", "1", "0")
    kinds = {c.get("name"): [e.tag for e in c] for c in root.iter("testcase")}
    assert kinds["manual.BIN"] == ["skipped"] and kinds["ok.bag"] == []
    assert [k for k, v in kinds.items() if v == ["failure"]] == [next(iter(kinds))]  # the long-named FAIL


def test_score_names_the_stretches_it_left_out(tmp_path: Path) -> None:
    from tests.metrics.test_engaged import ALT_HOLD, MANUAL, T0_US, _bin

    modes = [(T0_US - 500, ALT_HOLD), (T0_US + 8_050_000, MANUAL), (T0_US + 14_050_000, ALT_HOLD)]
    path, _, _ = _bin(tmp_path / "hold.BIN", modes)
    db = tmp_path / "r.duckdb"
    done = _uuvlab("score", str(path), "--db", str(db), "--window", "whole", "--no-cache", "--workers", "0")
    assert done.returncode == 0 and done.stderr == "", done.stdout + done.stderr
    line = next(ln for ln in done.stdout.splitlines() if ln.startswith("left out of hold.BIN"))
    assert line == (
        "left out of hold.BIN (no heading controller engaged): MANUAL (the pilot's sticks go straight to the motors) "
        "8.1-14.1 s"
    )
    assert "1 runs: 1 passed, 0 failed, 0 not evaluated" in done.stdout
