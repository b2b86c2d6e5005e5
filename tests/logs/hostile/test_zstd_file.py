"""A rosbag2 storage file compressed whole (``.db3.zstd``) is inflated to a temporary file:
bounded by a ratio to its own size and by the free disk, so a bomb is refused, not written."""

from __future__ import annotations

from pathlib import Path

import zstandard

from uuvlab.logs.readers import rosbag2

from .bounded import open_bounded


def _zstd_bag(tmp_path: Path) -> Path:
    """A short simulated run written as a sqlite3 bag compressed whole (zstd-file)."""
    from uuvlab.logs.writers import write_log
    from uuvlab.sim.runner import simulate
    from uuvlab.sim.scenarios import get_scenario

    run = simulate(get_scenario("pool-case-1"), duration_s=3.0)
    return write_log(run.records, tmp_path / "bag", "ros2-sqlite3", compression="zstd-file")


def test_a_file_compressed_whole_still_reads(tmp_path: Path) -> None:
    bag = _zstd_bag(tmp_path)
    assert [p.name for p in bag.glob("*.zstd")], "the writer should compress the storage file whole"
    got = open_bounded(bag)
    assert got.outcome == "ok", got.message
    assert got.rows["heading"] > 0


def test_a_zstd_bomb_is_refused_before_it_fills_the_disk(tmp_path: Path) -> None:
    bomb = b"\0" * (rosbag2.MAX_FILE_RATIO * 4 << 20)  # far beyond 200x its tiny compressed size and 64 MiB
    bag = _zstd_bag(tmp_path)
    (storage,) = bag.glob("*.zstd")
    storage.write_bytes(zstandard.ZstdCompressor().compress(bomb))
    assert storage.stat().st_size < 64 << 10
    got = open_bounded(bag)
    assert got.log_error, got
    assert "inflates beyond" in got.message and storage.name in got.message
    assert got.maxrss_mb < 600
