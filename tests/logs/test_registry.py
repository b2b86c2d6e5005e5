"""The reader and writer registries: every kind and format has one entry, and the entry is what runs."""

from __future__ import annotations

from pathlib import Path

import pytest

from uuvlab.logs import detect as kinds
from uuvlab.logs import open_log, open_raw
from uuvlab.logs.contract import COMPASS_TOPIC, HeadingReading, Record
from uuvlab.logs.errors import LogFormatError, LogWriteError
from uuvlab.logs.readers import registry
from uuvlab.logs.readers.base import Connection, RawLog
from uuvlab.logs.writers import COMPRESSIONS, FORMATS, WRITERS, LogFormat, write_log


def test_every_kind_detect_reports_has_a_reader_except_the_zip_container():
    detected = {
        kinds.ROS1,
        kinds.MCAP,
        kinds.SQLITE,
        kinds.ZSTD,
        kinds.ZIP,
        kinds.ROS2_DIR,
        kinds.DATAFLASH,
        kinds.TLOG,
    }
    assert set(registry.READERS) == detected - {kinds.ZIP}


def test_a_kind_without_reader_is_a_clear_error(tmp_path):
    with pytest.raises(LogFormatError, match="cannot be opened as tape"):
        registry.open_kind(tmp_path / "x", "tape")


def _fake_raw(path: Path) -> RawLog:
    conn = Connection(1, "/fake", "std_msgs/msg/String")
    return RawLog(path=path, format="fake", connections={1: conn}, iterate=lambda: iter([(1, 7, b"")]))


def test_open_raw_and_open_log_use_the_registered_reader(tmp_path, monkeypatch):
    path = write_log([Record(COMPASS_TOPIC, 1, HeadingReading(1, 2.0))], tmp_path / "one.mcap", "mcap")
    monkeypatch.setitem(registry.READERS, kinds.MCAP, _fake_raw)
    with open_raw(path) as raw:
        assert raw.format == "fake"
        assert list(raw.iterate()) == [(1, 7, b"")]
    log = open_log(path, cache=False)
    assert log.meta.format == "fake" and [t.name for t in log.meta.topics] == ["/fake"]


def test_formats_and_compressions_come_from_the_writer_registry():
    assert FORMATS == tuple(WRITERS)
    assert COMPRESSIONS == {name: f.compressions for name, f in WRITERS.items()}
    assert all(None in f.compressions for f in WRITERS.values())


def test_write_log_runs_the_registered_writer(tmp_path, monkeypatch):
    seen = []

    def fake(records, staged, path, compression):
        seen.append((list(records), path, compression))
        staged.write_bytes(b"written")
        return len(seen[-1][0])

    monkeypatch.setitem(WRITERS, "ros1", LogFormat(fake, (None, "bz2")))
    rec = Record(COMPASS_TOPIC, 1, HeadingReading(1, 2.0))
    out = write_log([rec], tmp_path / "x.bag", "ros1", compression="bz2")
    assert out.read_bytes() == b"written" and seen == [([rec], out, "bz2")]
    with pytest.raises(LogWriteError, match="offers compression bz2"):
        write_log([rec], tmp_path / "y.bag", "ros1", compression="lz4")


def test_an_unknown_format_is_a_clear_error(tmp_path):
    with pytest.raises(LogWriteError, match="unknown log format 'tape'; choose one of ros1"):
        write_log([], tmp_path / "x", "tape")
