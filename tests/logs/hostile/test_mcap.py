"""Hostile MCAP files: chunk bombs (D4) and a summary that lies (D13).

Every case is built in tmp_path from a simulated log written by uuvlab; the
bytes to change are found by walking the records (the footer, the summary
section, the chunks), and every open runs in a bounded child.
"""

from __future__ import annotations

import functools
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path

import lz4.frame
import pytest
import zstandard

from tests.logs.hostile.bounded import open_bounded
from tests.logs.paths import hostile
from uuvlab.logs.writers import write_log
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario

MAGIC = b"\x89MCAP0\r\n"
OP_FOOTER, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 0x02, 0x04, 0x05, 0x06
BOMB = {"zstd": 256 << 20, "lz4": 96 << 20}  # lz4 tops out near 250:1 and must fit in the chunk record
BOMB_RSS_MB = 600


@dataclass
class Rec:
    """One MCAP record: its opcode, where it starts and where its body lies."""

    op: int
    at: int
    body: int
    end: int


def records(buf: bytes, start: int, stop: int) -> list[Rec]:
    out, pos = [], start
    while pos + 9 <= stop:
        op, length = struct.unpack_from("<BQ", buf, pos)
        out.append(Rec(op, pos, pos + 9, pos + 9 + length))
        pos += 9 + length
    return out


def footer(buf: bytes) -> tuple[int, int, int]:
    """(footer record offset, summary start, summary CRC)."""
    at = len(buf) - 8 - 29
    op, _, start, _, crc = struct.unpack_from("<BQQQI", buf, at)
    assert op == OP_FOOTER
    return at, start, crc


def summary(buf: bytes) -> list[Rec]:
    at, start, _ = footer(buf)
    return records(buf, start, at)


def data_section(buf: bytes) -> list[Rec]:
    _, start, _ = footer(buf)
    return records(buf, len(MAGIC), start)


def chunk_fields(buf: bytes, chunk: Rec) -> tuple[int, int, str, int, int]:
    """(uncompressed size offset, uncompressed size, compression, records offset, records length)."""
    size = struct.unpack_from("<Q", buf, chunk.body + 16)[0]
    (klen,) = struct.unpack_from("<I", buf, chunk.body + 28)
    kind = buf[chunk.body + 32 : chunk.body + 32 + klen].decode()
    (rlen,) = struct.unpack_from("<Q", buf, chunk.body + 32 + klen)
    return chunk.body + 16, size, kind, chunk.body + 40 + klen, rlen


@functools.cache
def sim_records() -> list:
    return simulate(get_scenario("pool-case-1"), seed=5, duration_s=150.0).records


def write(tmp: Path, name: str, fmt: str = "mcap", compression: str | None = None) -> Path:
    path = tmp / name
    return path if path.exists() else write_log(sim_records(), path, fmt, compression=compression)


@functools.cache
def _bomb(kind: str) -> bytes:
    """``BOMB[kind]`` bytes of zeros compressed in 1 MiB steps (the test process never holds the 256 MiB:
    a child's peak RSS counts its parent's at the fork)."""
    block = bytes(1 << 20)
    if kind == "zstd":  # a frame that does not state its content size
        zc = zstandard.ZstdCompressor(write_content_size=False).compressobj()
        return b"".join(zc.compress(block) for _ in range(BOMB[kind] >> 20)) + zc.flush()
    lc = lz4.frame.LZ4FrameCompressor()  # begin() without a source size: no content size
    return lc.begin() + b"".join(lc.compress(block) for _ in range(BOMB[kind] >> 20)) + lc.flush()


def bombed(tmp: Path, kind: str, which: int, declared: int | None = None, bomb: bool = True) -> Path:
    """A ``kind`` MCAP whose chunk ``which`` inflates to ``BOMB[kind]`` (header: the original size or ``declared``).

    The bomb goes into the chunk record in place (padded: a record may hold
    more than its fields), so no offset in the file moves. ``bomb=False``:
    only the declared size changes.
    """
    src = write(tmp, f"{kind}.mcap", compression=kind)
    buf = bytearray(src.read_bytes())
    chunk = [r for r in data_section(bytes(buf)) if r.op == OP_CHUNK][which]
    size_at, _, _, rec_at, rlen = chunk_fields(bytes(buf), chunk)
    if bomb:
        data = _bomb(kind)
        assert len(data) <= rlen
        struct.pack_into("<Q", buf, rec_at - 8, len(data))
        buf[rec_at : rec_at + rlen] = data + b"\0" * (rlen - len(data))
    if declared is not None:
        struct.pack_into("<Q", buf, size_at, declared)
    out = tmp / f"bomb-{kind}-{which}-{declared}-{bomb}.mcap"
    out.write_bytes(buf)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["zstd", "lz4"])
def test_a_chunk_bomb_is_stopped_at_its_declared_size(tmp_path, kind):
    clean = open_bounded(write(tmp_path, f"{kind}.mcap", compression=kind))
    assert clean.outcome == "ok" and not clean.issues, clean.issues
    bound = clean.maxrss_mb + 100  # the child's own footprint and the file: far below the bomb
    # (chunk, declared size (None: the original), a bomb in it, what the declared size lets it cost in MiB)
    cases = [(0, None, True, 0), (0, 1 << 40, True, 0), (0, 32 << 20, True, 32), (0, 512 << 20, False, 0)]
    cases.append((1, None, True, 0))
    for which, declared, bomb, allowed in cases:
        got = open_bounded(bombed(tmp_path, kind, which, declared, bomb), timeout_s=60)
        assert got.maxrss_mb < bound + allowed * 1.25, (which, declared, bomb, got.maxrss_mb)
        assert "MemoryError" not in got.mro
        if which == 0:
            assert got.log_error and "LogCorruptError" in got.mro, got.traceback
        else:
            assert got.outcome == "ok" and "salvaged" in got.codes(), got.traceback
            assert 0 < got.message_count < clean.message_count and sum(got.rows.values()) > 0


def _flip_channel_opcode(buf: bytearray) -> None:
    """The summary's Channel record of /sim/ground_truth becomes a Message record."""
    for r in summary(bytes(buf)):
        if r.op == OP_CHANNEL and b"/sim/ground_truth" in buf[r.body : r.end]:
            buf[r.at] = OP_MESSAGE
            return
    raise AssertionError("no /sim/ground_truth channel in the summary")


@pytest.mark.parametrize("fmt", ["mcap", "ros2-mcap"])
def test_a_damaged_summary_is_rebuilt_from_the_data_section(tmp_path, fmt):
    name = "clean.mcap" if fmt == "mcap" else "clean-bag"
    src = write(tmp_path, name, fmt)
    file = src if fmt == "mcap" else next(src.glob("*.mcap"))
    clean = open_bounded(file)
    assert clean.outcome == "ok" and clean.rows["ground_truth"] > 0
    buf = bytearray(file.read_bytes())
    _flip_channel_opcode(buf)
    with_crc = tmp_path / "flipped-crc.mcap"
    with_crc.write_bytes(buf)
    # the same damage in a file without a summary CRC: only the summary's structure gives it away
    at, _, _ = footer(bytes(buf))
    struct.pack_into("<I", buf, at + 25, 0)
    no_crc = tmp_path / "flipped-no-crc.mcap"
    no_crc.write_bytes(buf)
    for path in (with_crc, no_crc):
        got = open_bounded(path)
        assert got.outcome == "ok", got.traceback
        assert "summary-damaged" in got.codes()
        assert got.rows == clean.rows and got.message_count == clean.message_count


def test_a_summary_crc_mismatch_alone_is_reported(tmp_path):
    src = write(tmp_path, "clean.mcap")
    buf = bytearray(src.read_bytes())
    at, start, crc = footer(bytes(buf))
    assert crc == zlib.crc32(bytes(buf[start : at + 25]))
    chan = next(r for r in summary(bytes(buf)) if r.op == OP_CHANNEL)
    buf[chan.end - 1] ^= 0x01  # the last byte of a channel's metadata
    path = tmp_path / "summary-flip.mcap"
    path.write_bytes(buf)
    clean = open_bounded(src)
    got = open_bounded(path)
    assert got.outcome == "ok" and "summary-damaged" in got.codes()
    assert any("CRC" in i[1] for i in got.issues)
    assert got.rows == clean.rows


def test_a_chunk_index_pointing_nowhere_is_inconsistent(tmp_path):
    src = write(tmp_path, "clean.mcap")
    buf = bytearray(src.read_bytes())
    index = next(r for r in summary(bytes(buf)) if r.op == 0x08)
    (chunk_at,) = struct.unpack_from("<Q", buf, index.body + 16)
    struct.pack_into("<Q", buf, index.body + 16, chunk_at + 1)
    at, _, _ = footer(bytes(buf))
    struct.pack_into("<I", buf, at + 25, 0)  # no CRC: the structure must tell
    path = tmp_path / "index-off.mcap"
    path.write_bytes(buf)
    got = open_bounded(path)
    assert got.outcome == "ok" and "summary-damaged" in got.codes()
    assert got.rows == open_bounded(src).rows


@pytest.mark.parametrize(
    "rel",
    ["R10-mcap-zstd-no-content-size-declared-16GiB/x.mcap", "R10b-mcap-zstd-no-content-size-declared-1TiB/x.mcap"],
)
def test_reproducers_r10_zstd_without_content_size(rel):
    got = open_bounded(hostile(rel), timeout_s=30)
    assert got.log_error, got.traceback
    assert got.maxrss_mb < BOMB_RSS_MB


def test_reproducer_r03_mcap_part():
    """R03's storage file read as a plain MCAP: a flipped channel id (CRC 0: not detectable) is reported."""
    got = open_bounded(hostile("R03-ros2-mcap-flip-56159/case-3.mcap"))
    assert got.outcome == "ok" or got.log_error, got.traceback
    if got.outcome == "ok":
        assert "unknown-connection" in got.codes()
