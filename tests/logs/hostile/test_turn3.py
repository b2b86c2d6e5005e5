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
    assert list(modes["mode"]) == ["MODE_invalid"]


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


_FLIP_CACHE = r"""
import json, os, random, shutil, sys, zlib
from pathlib import Path
os.environ["UUVLAB_CACHE_DIR"] = sys.argv[1]
from uuvlab.logs import cache
from uuvlab.logs.open import open_log, sha256_of
log_path = sys.argv[2]
log = open_log(log_path)  # stores the entry
sha = sha256_of(log_path)
root = Path(sys.argv[1])
entry = next(p for p in root.iterdir() if p.is_dir() and not p.name.startswith("."))
good = root / "good"
shutil.copytree(entry, good)
rng = random.Random(26)
served = dropped = 0
for i in range(int(sys.argv[3])):
    shutil.rmtree(entry, ignore_errors=True)
    shutil.copytree(good, entry)
    name = rng.choice(["plan", "heading", "ranges", "thrusters"]) + ".arrow"
    f = entry / name
    b = bytearray(f.read_bytes())
    for _ in range(rng.randint(1, 4)):
        b[rng.randrange(len(b))] = rng.randrange(256)
    f.write_bytes(bytes(b))
    digests = json.loads((entry / "digests.json").read_text())
    digests["files"][name] = cache.file_digest(bytes(b))  # the digest recomputed: only validation is left
    (entry / "digests.json").write_text(json.dumps(digests))
    got = cache.load(entry.name, Path(log_path), sha256=sha)
    if got is None:
        dropped += 1
        continue
    served += 1
    for df in got.tables.values():  # every value touched: a bad offset would read outside the map here
        for c in df.columns:
            list(df[c])
print(json.dumps({"served": served, "dropped": dropped}))
"""


@pytest.mark.timeout(600)
def test_h13_a_cache_table_rewritten_with_its_digest_is_validated_not_trusted(tmp_path: Path) -> None:
    """Changed bytes in a cached table, digests recomputed: the entry is dropped or is still a sound table;
    never a crash (score died with exit 139) or an ArrowException."""
    import json
    import subprocess
    import sys

    from ..paths import REPO

    log = tmp_path / "run.bag"
    shutil.copy(TURN3 / "check-toml-deep" / "run.bag", log)
    done = subprocess.run(
        [sys.executable, "-c", _FLIP_CACHE, str(tmp_path / "cache"), str(log), "150"],
        capture_output=True,
        text=True,
        timeout=500,
        cwd=REPO,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    counts = json.loads(done.stdout.splitlines()[-1])
    assert counts["dropped"] > 0 and counts["served"] + counts["dropped"] == 150


@pytest.mark.timeout(300)
def test_h13_a_cache_table_of_another_type_is_dropped_and_the_log_read_again(tmp_path: Path, monkeypatch) -> None:
    import json

    import pyarrow as pa
    import pyarrow.ipc as ipc

    from uuvlab.logs import cache
    from uuvlab.logs.open import open_log

    monkeypatch.setenv("UUVLAB_CACHE_DIR", str(tmp_path / "cache"))
    log = tmp_path / "run.bag"
    shutil.copy(TURN3 / "check-toml-deep" / "run.bag", log)
    first = open_log(log)
    entry = next(p for p in (tmp_path / "cache").iterdir() if p.is_dir())
    heading = first.tables["heading"]
    bad = pa.table({c: pa.array([str(v) for v in heading[c]]) for c in heading.columns})  # every column text
    sink = pa.BufferOutputStream()
    with ipc.new_file(sink, bad.schema) as w:
        w.write_table(bad)
    data = sink.getvalue().to_pybytes()
    (entry / "heading.arrow").write_bytes(data)
    digests = json.loads((entry / "digests.json").read_text())
    digests["files"]["heading.arrow"] = cache.file_digest(data)
    (entry / "digests.json").write_text(json.dumps(digests))
    again = open_log(log)
    assert again.tables["heading"].equals(heading)
    assert str(again.tables["heading"]["heading_deg"].dtype) == "float64"
