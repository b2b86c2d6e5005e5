"""Checksums where the format has them: every MCAP uuvlab writes carries real CRCs, and
``uuvlab inspect`` says when a file has nothing to check its bytes against."""

from __future__ import annotations

import functools
import io
import struct
from pathlib import Path

import pytest
import zstandard
from mcap.reader import make_reader
from mcap.records import Chunk, DataEnd, Footer
from mcap.stream_reader import StreamReader
from rosbags.highlevel import AnyReader

from tests.logs.hostile.bounded import open_bounded
from uuvlab.cli import main
from uuvlab.logs.writers import write_log
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario

OP_CHUNK = 0x06


@functools.cache
def sim_records() -> list:
    return simulate(get_scenario("pool-case-1"), seed=7, duration_s=20.0).records


def storage_bytes(bag: Path) -> bytes:
    """The MCAP storage file of a ros2-mcap bag (unpacked when compressed whole)."""
    f = next(bag.glob("*.mcap*"))
    data = f.read_bytes()
    return zstandard.ZstdDecompressor().stream_reader(io.BytesIO(data)).read() if f.suffix == ".zstd" else data


@pytest.mark.parametrize("compression", [None, "zstd", "zstd-message", "zstd-file"])
def test_ros2_mcap_storage_carries_real_crcs_and_stays_readable(tmp_path, compression):
    bag = write_log(sim_records(), tmp_path / "bag", "ros2-mcap", compression=compression)
    data = storage_bytes(bag)
    recs = list(StreamReader(io.BytesIO(data), emit_chunks=True, validate_crcs=True).records)
    chunks = [r for r in recs if isinstance(r, Chunk)]
    assert chunks and all(c.uncompressed_crc != 0 for c in chunks)
    assert all(r.data_section_crc != 0 for r in recs if isinstance(r, DataEnd))
    assert all(r.summary_crc != 0 for r in recs if isinstance(r, Footer))
    reader = make_reader(io.BytesIO(data), validate_crcs=True)
    assert sum(1 for _ in reader.iter_messages()) == len(sim_records())
    with AnyReader([bag]) as r:
        assert sum(1 for _ in r.messages()) == len(sim_records())


def test_a_flipped_byte_in_a_ros2_mcap_chunk_is_found(tmp_path):
    bag = write_log(sim_records(), tmp_path / "bag", "ros2-mcap")
    f = next(bag.glob("*.mcap"))
    buf = bytearray(f.read_bytes())
    pos = 8
    while True:  # the first chunk, found by walking the records
        op, length = struct.unpack_from("<BQ", buf, pos)
        if op == OP_CHUNK:
            break
        pos += 9 + length
    buf[pos + 9 + length // 2] ^= 0x40  # a byte in the middle of its records
    f.write_bytes(buf)
    got = open_bounded(bag)
    assert got.log_error or "salvaged" in got.codes(), got.issues
    assert "CRC" in (got.message + " ".join(i[1] for i in got.issues))


def _checksums_line(path: Path, capsys) -> str:
    assert main(["inspect", str(path), "--no-cache"]) == 0
    return next(x for x in capsys.readouterr().out.splitlines() if x.startswith("checksums:"))


def test_inspect_says_when_there_is_nothing_to_check(tmp_path, capsys):
    recs = sim_records()
    assert "none" in _checksums_line(write_log(recs, tmp_path / "a.bag", "ros1"), capsys)
    assert "none" in _checksums_line(write_log(recs, tmp_path / "sq", "ros2-sqlite3"), capsys)
    mcap = write_log(recs, tmp_path / "a.mcap", "mcap")
    assert "checked" in _checksums_line(mcap, capsys)
    bag = write_log(recs, tmp_path / "m", "ros2-mcap")
    assert "checked" in _checksums_line(bag, capsys)
    # an MCAP with its chunk CRCs zeroed (what rosbags writes): nothing to check
    buf = bytearray(mcap.read_bytes())
    pos = 8
    while pos + 9 <= len(buf):
        op, length = struct.unpack_from("<BQ", buf, pos)
        if op == OP_CHUNK:
            struct.pack_into("<I", buf, pos + 9 + 24, 0)
        pos += 9 + length
    zero = tmp_path / "zero.mcap"
    zero.write_bytes(buf)
    line = _checksums_line(zero, capsys)
    assert "none" in line and "0" in line
