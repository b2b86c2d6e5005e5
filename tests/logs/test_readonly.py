"""Reading never modifies an input: hashes and folder listings before and after are equal."""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import pytest

from tests.logs.paths import public
from uuvlab.logs import open_log
from uuvlab.logs.errors import MissingTypeError
from uuvlab.logs.writers import write_log
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario


def _snapshot(root: Path) -> dict:
    files = [root] if root.is_file() else sorted(p for p in root.rglob("*"))
    return {
        str(p): (hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "dir", p.stat().st_mtime_ns)
        for p in files
    }


@pytest.mark.parametrize("fmt", ["ros1", "ros2-sqlite3", "ros2-mcap", "mcap", "mcap-ros1"])
def test_written_logs_are_untouched(tmp_path, fmt):
    run = simulate(get_scenario("pool-case-1"), seed=1, duration_s=2.0)
    p = write_log(run.records, tmp_path / "log", fmt)
    before, listing = _snapshot(p), sorted(x.name for x in tmp_path.rglob("*"))
    open_log(p, cache=False)
    open_log(p, cache=True)  # the cache lives elsewhere
    assert _snapshot(p) == before
    assert sorted(x.name for x in tmp_path.rglob("*")) == listing


def test_wal_mode_db3_makes_no_shm_or_wal(tmp_path):
    # a public bag whose -shm/-wal companions show it was recorded in WAL mode
    src = public("ros2-rosbag2/crystal/rosbag2_tests/resources/cdr_test")
    db = tmp_path / "bag" / "cdr_test.db3"
    db.parent.mkdir()
    shutil.copy2(src / "cdr_test.db3", db)  # the database alone, without its companions
    import sqlite3

    mode = sqlite3.connect(f"file:{db}?mode=ro&immutable=1", uri=True).execute("PRAGMA journal_mode").fetchone()[0]
    before = _snapshot(db.parent)
    with pytest.raises(MissingTypeError, match="test_msgs"):
        open_log(db, cache=False)  # test_msgs types are not defined: an error, but a read-only one
    assert _snapshot(db.parent) == before
    assert sorted(p.name for p in db.parent.iterdir()) == ["cdr_test.db3"], mode


def test_public_sqlite_bag_folder_is_untouched(tmp_path):
    src = public("ros2-rosbag2/rolling/rosbag2_py/test/resources/sqlite3/talker")
    dst = tmp_path / "talker"
    shutil.copytree(src, dst)
    before = _snapshot(dst)
    log = open_log(dst, cache=False)
    assert log.meta.message_count == 20
    assert _snapshot(dst) == before
