"""Issue 26's ArduSub and special-file reproducers (``tests/data/hostile/turn3``), one test per H-number.

Each is opened in a bounded child (``open_bounded``: ``RLIMIT_AS`` 2 GiB, a wall-clock
timeout), so a hang or a runaway allocation fails the test instead of the machine: a
salvaged MissionLog with an issue saying what was kept, or a one-line LogError.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from ..paths import HOSTILE
from .bounded import cli_bounded, open_bounded

TURN3 = HOSTILE / "turn3"
#: a 300 KB ArduSub log never needs more than this (pymavlink's indexer grew to 4.7 GB on H10)
PEAK_RSS_MB = 600


def _messages(rel: str) -> int:
    got = open_bounded(TURN3 / rel, timeout_s=120)
    assert got.outcome == "ok", got
    return got.message_count


@pytest.mark.timeout(300)
@pytest.mark.parametrize(
    ("damaged", "base"),
    [
        ("ardu-syn-bin-ATT-f-inf.BIN", "ardu-syn-bin-base.BIN"),
        ("ardu-syn-tlog-yaw-inf.tlog", "ardu-syn-tlog-base.tlog"),
    ],
)
def test_h7_an_infinity_in_a_valid_record_is_a_nan_with_an_issue_not_the_end(damaged: str, base: str) -> None:
    got = open_bounded(TURN3 / damaged, timeout_s=120)
    assert got.outcome == "ok", got
    assert "salvaged" not in got.codes(), got.issues
    assert any("infinite values" in i[1] and "NaN" in i[1] for i in got.issues), got.issues
    # every message read: the damaged one's value is NaN (the heading it gave is dropped), not the rest
    assert got.message_count >= _messages(base) - 1


@pytest.mark.timeout(300)
@pytest.mark.parametrize("name", ["ardu-tlog-trunc-02@34172.tlog", "ardu-tlog-trunc-03@49373.tlog"])
def test_h9_a_tlog_cut_inside_a_record_time_says_salvaged(name: str) -> None:
    got = open_bounded(TURN3 / name, timeout_s=120)
    assert got.outcome == "ok", got
    assert any(i[0] == "salvaged" and "cut off" in i[1] for i in got.issues), got.issues


@pytest.mark.timeout(300)
def test_h10_fmt_length_0_is_a_damaged_type_not_an_endless_index() -> None:
    got = open_bounded(TURN3 / "ardu-bin-ATT-len-0.BIN", timeout_s=120)
    assert got.outcome == "ok", got
    assert any(i[0] == "bad-data" and "damaged format record" in i[1] for i in got.issues), got.issues
    assert got.message_count > 1000
    assert got.maxrss_mb < PEAK_RSS_MB, got.maxrss_mb
    done = cli_bounded(["inspect", "--no-cache", str(TURN3 / "ardu-bin-ATT-len-0.BIN")], timeout_s=120)
    assert done.returncode == 0, done.stderr


@pytest.mark.timeout(300)
@pytest.mark.parametrize(
    "name", ["ardu-syn-bin-TimeUS-first-max.BIN", "ardu-syn-bin-TimeUS-2^63.BIN", "ardu-syn-bin-GPS-GWk-max.BIN"]
)
def test_h11_times_past_int64_and_gps_week_65535_are_read(name: str) -> None:
    got = open_bounded(TURN3 / name, timeout_s=120)
    assert got.outcome == "ok", got
    assert got.message_count >= _messages("ardu-syn-bin-base.BIN")  # the GPS one holds GPS records too
    if "TimeUS" in name:
        assert any("past int64" in i[1] for i in got.issues), got.issues
    done = cli_bounded(["inspect", "--no-cache", str(TURN3 / name)], timeout_s=120)
    assert done.returncode == 0, done.stderr


@pytest.mark.timeout(300)
@pytest.mark.parametrize("name", ["ardu-syn-bin-MODE-f-nan.BIN", "ardu-syn-bin-MODE-f-inf.BIN"])
def test_h14_a_mode_number_that_is_no_number_is_an_unknown_mode(name: str) -> None:
    from uuvlab.logs import open_log
    from uuvlab.logs.ardulog import modes_table

    modes = modes_table(open_log(TURN3 / name, cache=False))
    assert list(modes["mode"]) == ["mode ?"]


@pytest.mark.timeout(300)
@pytest.mark.parametrize("name", ["ardu-bin-ATT-name-PARM.BIN", "ardu-bin-PARM-fmt-swapped.BIN"])
def test_h14_diff_of_a_damaged_parm_format_is_a_diff(name: str) -> None:
    done = cli_bounded(["diff", str(TURN3 / name), str(TURN3 / name)], timeout_s=120)
    assert done.returncode in (0, 1), done.stderr
    assert "internal error" not in done.stderr


@pytest.mark.timeout(120)
@pytest.mark.parametrize("verb", [["inspect"], ["replay"], ["report", "--html", "{tmp}/r.html"], ["resim"]])
def test_h18_a_fifo_is_refused_before_it_is_opened(tmp_path: Path, verb: list[str]) -> None:
    fifo = tmp_path / "f.bag"
    os.mkfifo(fifo)
    argv = [verb[0], str(fifo), *(a.format(tmp=tmp_path) for a in verb[1:])]
    done = cli_bounded(argv, timeout_s=60)  # a blocked open is a TimeoutExpired: the test fails
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "not a regular file" in done.stderr


@pytest.mark.timeout(120)
def test_h18_a_topic_map_that_is_a_device_or_fifo_is_refused(tmp_path: Path) -> None:
    log = tmp_path / "run.bag"
    shutil.copy(TURN3 / "check-toml-deep" / "run.bag", log)
    fifo = tmp_path / "map.toml"
    os.mkfifo(fifo)
    for topic_map in ("/dev/zero", str(fifo)):
        done = cli_bounded(["inspect", "--no-cache", "--topic-map", topic_map, str(log)], timeout_s=60)
        assert done.returncode == 2, done.stderr
        assert done.stderr.count("\n") == 1 and "not a regular file" in done.stderr
