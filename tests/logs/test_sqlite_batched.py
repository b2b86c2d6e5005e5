"""rosbag2 sqlite3 read in batches (issue 15): apsw's scan, rows as columns, payloads joined and decoded at once.

The batched path must give exactly what the per-message loop gives from the
same file and what the ROS 1 and MCAP readers give from the same records;
apsw's scan exactly what Python's sqlite3 gives, damaged files included
(its first error hands the scan back to sqlite3); a connection whose layout
varies goes to rosbags message by message, counted, every value kept.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest

from tests.logs.test_vector import open_frames_counted
from uuvlab.logs import columns, open_log
from uuvlab.logs.errors import LogCorruptError
from uuvlab.logs.ingest import intake as intake_module
from uuvlab.logs.ingest.build import build_mission
from uuvlab.logs.ingest.intake import Batched
from uuvlab.logs.ingest.vector import COUNTERS, MAX_GROUPS
from uuvlab.logs.model import MissionLog
from uuvlab.logs.readers import rosbag2, rosbag2_sqlite
from uuvlab.logs.readers.registry import open_raw
from uuvlab.logs.types import typestore
from uuvlab.logs.writers import write_log
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario

#: 60 s of pool-case-1: ~7,800 messages, so the scan takes two sqlite batches (BATCH = 4096)
DURATION_S = 60.0


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    run = simulate(get_scenario("pool-case-1"), seed=3, duration_s=DURATION_S)
    d = tmp_path_factory.mktemp("batched")
    return {fmt: write_log(run.records, d / f"run-{fmt}", fmt) for fmt in ("ros1", "mcap", "ros2-sqlite3")}


def per_message(path: Path) -> MissionLog:
    """The log read by intake's per-message loop: the reader's iterate as a plain callable (no batches)."""
    with open_raw(path) as raw:
        assert isinstance(raw.iterate, Batched) == (path.suffix not in (".bag", ".mcap"))
        whole = raw.iterate
        raw.iterate = lambda: whole()
        return build_mission(raw, None, sha256="")


def assert_same(got: MissionLog, want: MissionLog) -> None:
    assert got.meta.message_count == want.meta.message_count
    for name in columns.TABLES:
        assert got.tables[name].equals(want.tables[name]), name
    assert [(i.code, i.message, i.topic) for i in got.issues] == [(i.code, i.message, i.topic) for i in want.issues]
    assert got.config_json == want.config_json


def test_sqlite_tables_equal_ros1_mcap_and_the_per_message_loop(
    written: dict[str, Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    # small batches and windows: payloads held across batches, decoded many times
    monkeypatch.setattr(rosbag2, "BATCH", 300)
    monkeypatch.setattr(intake_module, "WINDOW", 1000)
    monkeypatch.setattr(intake_module, "HELD_BYTES", 20_000)
    before = COUNTERS.copy()
    got = open_log(written["ros2-sqlite3"], cache=False)
    assert COUNTERS["batches"] - before["batches"] > 7 * 9  # more than 7 windows of 9 batched connections
    assert COUNTERS["fallback_messages"] == before["fallback_messages"]
    assert got.issues == []
    assert_same(got, per_message(written["ros2-sqlite3"]))
    for fmt in ("ros1", "mcap"):
        assert_same(got, open_log(written[fmt], cache=False))


def test_apsw_scans_what_sqlite3_scans(written: dict[str, Path], monkeypatch: pytest.MonkeyPatch) -> None:
    db = next(written["ros2-sqlite3"].glob("*.db3"))
    with open_raw(db) as raw:
        storage = raw.iterate._opened[0][0]  # type: ignore[attr-defined]
        assert storage.fast_batches(10) is not None  # apsw is there (rosbags needs it): the fast scan is taken
    fast = open_log(written["ros2-sqlite3"], cache=False)
    monkeypatch.setattr(rosbag2_sqlite, "apsw", None)
    assert_same(fast, open_log(written["ros2-sqlite3"], cache=False))


def _damaged(src: Path, dest: Path, *sql: str) -> Path:
    db = dest / "run.db3"
    db.write_bytes(next(src.glob("*.db3")).read_bytes())
    with sqlite3.connect(db) as con:
        for q in sql:
            con.execute(q)
    return db


def _both(path: Path, monkeypatch: pytest.MonkeyPatch) -> tuple[MissionLog, MissionLog]:
    """The log read with apsw's scan, and with sqlite3's alone."""
    fast = open_log(path, cache=False)
    with monkeypatch.context() as m:
        m.setattr(rosbag2_sqlite, "apsw", None)
        return fast, open_log(path, cache=False)


def test_a_text_apsw_cannot_decode_hands_the_scan_to_sqlite3(
    written: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # a data cell holding text that is not UTF-8, past the first batch: apsw raises, sqlite3 reads it as damage
    intact = open_log(written["ros2-sqlite3"], cache=False)
    db = _damaged(written["ros2-sqlite3"], tmp_path, "UPDATE messages SET data = CAST(x'ff41' AS TEXT) WHERE id = 5000")
    with open_raw(db) as raw:
        scan = raw.iterate._opened[0][0].fast_batches(4096)  # type: ignore[attr-defined]
        assert next(scan) and pytest.raises(UnicodeDecodeError, next, scan)  # apsw stops in the second batch
    fast, plain = _both(db, monkeypatch)
    assert_same(fast, plain)
    assert fast.meta.message_count == intact.meta.message_count - 1
    assert [i.code for i in fast.issues] == ["damaged-rows"]


def test_truncated_db3_salvages_the_same_with_either_scan(
    written: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(rosbag2, "BATCH", 256)  # salvage keeps whole batches: small ones tell the cuts apart
    data = next(written["ros2-sqlite3"].glob("*.db3")).read_bytes()
    kept = []
    for frac in (0.3, 0.6, 0.8, 0.95):
        p = tmp_path / f"cut-{frac}.db3"
        p.write_bytes(data[: (int(len(data) * frac) // 4096) * 4096 + 1000])
        try:
            fast, plain = _both(p, monkeypatch)
        except LogCorruptError as err:  # nothing readable: sqlite3 alone says the same
            with monkeypatch.context() as m, pytest.raises(LogCorruptError) as plain_err:
                m.setattr(rosbag2_sqlite, "apsw", None)
                open_log(p, cache=False)
            assert str(plain_err.value) == str(err)
            kept.append(0)
            continue
        assert_same(fast, plain)
        assert "salvaged" in [i.code for i in fast.issues]
        kept.append(fast.meta.message_count)
    assert kept == sorted(kept) and 0 < kept[1] < kept[-1], kept


def test_a_layout_that_varies_goes_per_message_counted_and_every_value_is_kept(tmp_path: Path) -> None:
    """A rosbag2 sqlite3 bag (rosbags' writer) whose probe topic changes frame_id on every message."""
    from rosbags.rosbag2 import Writer

    store = typestore("ros2")
    cls, hdr, t = (
        store.types[n] for n in ("sensor_msgs/msg/Range", "std_msgs/msg/Header", "builtin_interfaces/msg/Time")
    )
    n = 3 * MAX_GROUPS
    bag = tmp_path / "frames"
    t0 = 1_700_000_000
    with Writer(bag, version=8) as w:
        conn = w.add_connection("/sonar/bow_right", "sensor_msgs/msg/Range", typestore=store)
        for k in range(n):
            msg = cls(hdr(t(t0 + k, 0), f"probe_{k:04d}"), 0, 0.1, 0.25, 8.0, 1.0 + k / 8)
            w.write(conn, (t0 + k) * 1_000_000_000, bytes(store.serialize_cdr(msg, "sensor_msgs/msg/Range")))
    log = open_frames_counted(bag, n, t0)
    assert_same(log, per_message(bag))
