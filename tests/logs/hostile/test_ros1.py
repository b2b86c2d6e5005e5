"""Hostile ROS 1 bags: truncated uncompressed chunks (D2), a damaged connection id (D3), chunk bombs (D4).

Every case is built in tmp_path from a simulated bag; the bytes to damage are
found by walking the bag's records (never fixed offsets), and every open runs
in a bounded child (``bounded.open_bounded``).
"""

from __future__ import annotations

import bz2
import functools
import struct
from dataclasses import dataclass
from pathlib import Path

import lz4.frame
import pytest

from tests.logs.hostile.bounded import open_bounded
from tests.logs.paths import hostile
from uuvlab.logs import open_log
from uuvlab.logs.writers import write_log
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario

MAGIC = b"#ROSBAG V2.0\n"
OP_MSG, OP_CHUNK, OP_CONN = 2, 5, 7
BOMB = 256 << 20  # what a bomb chunk inflates to (its header declares the original, < 1 MiB)
BOMB_RSS_MB = 600


@dataclass
class Rec:
    """One record of a bag: where its header and data lie (absolute offsets), and its fields."""

    at: int  # start of the record (its header length)
    fields: dict[str, bytes]
    d0: int  # data start
    d1: int  # data end

    @property
    def op(self) -> int:
        return self.fields["op"][0]


def records(buf: bytes, start: int = 0, base: int = 0) -> list[Rec]:
    """The records of ``buf`` from ``start``; offsets shifted by ``base`` (a chunk's data start)."""
    out, pos = [], start
    while pos + 8 <= len(buf):
        (hlen,) = struct.unpack_from("<I", buf, pos)
        fields, p = {}, pos + 4
        while p < pos + 4 + hlen:
            (n,) = struct.unpack_from("<I", buf, p)
            name, _, value = buf[p + 4 : p + 4 + n].partition(b"=")
            fields[name.decode()] = value
            p += 4 + n
        (dlen,) = struct.unpack_from("<I", buf, p)
        if p + 4 + dlen > len(buf):
            break
        out.append(Rec(base + pos, fields, base + p + 4, base + p + 4 + dlen))
        pos = p + 4 + dlen
    return out


def top(buf: bytes) -> list[Rec]:
    return records(buf, len(MAGIC))


def chunk_records(buf: bytes, chunk: Rec) -> list[Rec]:
    """The records inside an uncompressed chunk, at absolute file offsets."""
    return records(buf[chunk.d0 : chunk.d1], 0, chunk.d0)


def sim_records(duration_s: float = 150.0) -> list:
    return simulate(get_scenario("pool-case-1"), seed=3, duration_s=duration_s).records


@pytest.fixture(scope="module")
def plain_bag(tmp_path_factory) -> tuple[Path, list]:
    recs = sim_records()
    return write_log(recs, tmp_path_factory.mktemp("ros1") / "run.bag", "ros1"), recs


def rows_of_prefix(recs: list, k: int, tmp: Path) -> dict[str, int]:
    """Rows per table of a clean read of the first ``k`` messages (what salvage must give)."""
    path = tmp / f"prefix-{k}.bag"
    log = open_log(path if path.exists() else write_log(recs[:k], path, "ros1"), cache=False)
    return {name: len(t) for name, t in log.tables.items()}


def cut_points(buf: bytes) -> list[tuple[int, int]]:
    """(cut offset, whole messages before it) for cuts inside chunks: mid-data, mid-header, on a boundary."""
    chunks = [r for r in top(buf) if r.op == OP_CHUNK]
    assert len(chunks) >= 2, "the test bag needs two chunks"
    msgs = [[r for r in chunk_records(buf, c) if r.op == OP_MSG] for c in chunks]
    out: list[tuple[int, int]] = []
    for i in (0, len(chunks) - 1):
        before = sum(len(m) for m in msgs[:i])
        j = len(msgs[i]) // 2
        m = msgs[i][j]
        out += [((m.d0 + m.d1) // 2, before + j), (m.at + 6, before + j), (m.at, before + j)]
    return out


@pytest.mark.slow
def test_truncated_uncompressed_bag_keeps_the_rows_before_the_cut(plain_bag, tmp_path):
    path, recs = plain_bag
    buf = path.read_bytes()
    clean = open_log(path, cache=False)
    assert sum(len(t) for t in clean.tables.values()) > 0
    for cut, k in cut_points(buf):
        cut_path = tmp_path / f"cut-{cut}.bag"
        cut_path.write_bytes(buf[:cut])
        got = open_bounded(cut_path)
        assert got.outcome == "ok", (cut, got.message, got.traceback)
        assert "salvaged" in got.codes()
        assert got.message_count == k
        want = rows_of_prefix(recs, k, tmp_path)
        assert sum(got.rows.values()) > 0 and got.rows == want, (cut, got.rows, want)


@pytest.mark.slow
def test_a_damaged_connection_id_is_not_an_allocation(plain_bag, tmp_path):
    path, _ = plain_bag
    buf = bytearray(path.read_bytes())
    chunk = next(r for r in top(bytes(buf)) if r.op == OP_CHUNK)
    inner = chunk_records(bytes(buf), chunk)
    conns = {struct.unpack("<I", r.fields["conn"])[0]: r.fields["topic"].decode() for r in inner if r.op == OP_CONN}
    msg = next(
        r for r in inner if r.op == OP_MSG and conns[struct.unpack("<I", r.fields["conn"])[0]] == "/compass/heading"
    )
    # the conn field's value: find "conn=" inside the record header
    at = bytes(buf).index(b"conn=", msg.at, msg.d0) + len(b"conn=")
    clean = open_bounded(path)
    for value in (0xFF000000 | buf[at], 0xFFFFFFFF):
        bad = bytearray(buf)
        struct.pack_into("<I", bad, at, value)
        p = tmp_path / f"conn-{value:x}.bag"
        p.write_bytes(bad)
        got = open_bounded(p, limit_bytes=1 << 30)
        assert got.outcome == "ok", got.traceback
        assert "unknown-connection" in got.codes()
        assert got.rows["heading"] == clean.rows["heading"] - 1
        assert got.maxrss_mb < BOMB_RSS_MB


@functools.cache
def _bomb(compression: str) -> bytes:
    """256 MiB of zeros compressed in 1 MiB steps (the test process never holds the 256 MiB:
    a child's peak RSS counts its parent's at the fork)."""
    block = bytes(1 << 20)
    if compression == "bz2":
        bc = bz2.BZ2Compressor(9)
        return b"".join(bc.compress(block) for _ in range(BOMB >> 20)) + bc.flush()
    lc = lz4.frame.LZ4FrameCompressor()  # begin() without a source size: no content size
    return lc.begin() + b"".join(lc.compress(block) for _ in range(BOMB >> 20)) + lc.flush()


def _bomb_bag(tmp_path: Path, compression: str, which: int) -> Path:
    """A ``compression`` bag whose chunk ``which`` inflates to 256 MiB while its header declares the original.

    The chunk's data and data length are replaced and the bag header's
    ``index_pos`` moved by the difference, so the index is still found.
    """
    path = tmp_path / f"{compression}.bag"
    if not path.exists():
        write_log(sim_records(), path, "ros1", compression=compression)
    buf = bytearray(path.read_bytes())
    bag_header, *rest = top(bytes(buf))
    target = [r for r in rest if r.op == OP_CHUNK][which]
    bomb = _bomb(compression)
    delta = len(bomb) - (target.d1 - target.d0)
    at = bytes(buf).index(b"index_pos=", bag_header.at, bag_header.d0) + len(b"index_pos=")
    struct.pack_into("<Q", buf, at, struct.unpack_from("<Q", buf, at)[0] + delta)
    struct.pack_into("<I", buf, target.d0 - 4, len(bomb))
    buf[target.d0 : target.d1] = bomb
    out = tmp_path / f"bomb-{compression}-{which}.bag"
    out.write_bytes(buf)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("compression", ["bz2", "lz4"])
def test_a_chunk_bomb_is_stopped_at_its_declared_size(tmp_path, compression):
    clean = open_bounded(_bomb_bag(tmp_path, compression, 0).with_name(f"{compression}.bag"))
    assert clean.outcome == "ok" and "salvaged" not in clean.codes()
    # the child's own footprint (python, numpy, pandas) plus the bag: far below the 256 MiB of the bomb
    bound = clean.maxrss_mb + 100
    got = open_bounded(_bomb_bag(tmp_path, compression, 0), timeout_s=60)
    assert got.log_error and "LogCorruptError" in got.mro, got.traceback
    assert "declares" in got.message
    assert got.maxrss_mb < bound
    got = open_bounded(_bomb_bag(tmp_path, compression, 1), timeout_s=60)
    assert got.outcome == "ok", got.traceback
    assert "salvaged" in got.codes() and sum(got.rows.values()) > 0
    assert got.maxrss_mb < bound
    assert got.message_count < clean.message_count


def test_reproducer_r01_truncated_uncompressed_keeps_rows():
    got = open_bounded(hostile("R01-ros1-uncompressed-truncated-500000.bag"))
    assert got.outcome == "ok" and "salvaged" in got.codes()
    assert got.rows["heading"] > 0 and got.rows["ranges"] > 0


def test_reproducer_r02_conn_byte_is_reported_not_allocated():
    got = open_bounded(hostile("R02-ros1-conn-byte-14941-00-to-ff.bag"), limit_bytes=1 << 30)
    assert got.outcome == "ok" and "unknown-connection" in got.codes()
    assert got.maxrss_mb < BOMB_RSS_MB


def test_reproducer_r11_bz2_bomb_is_bounded():
    got = open_bounded(hostile("R11-ros1-bz2-chunk-bomb-1GiB/bomb.bag"), timeout_s=30)
    assert got.log_error, got.traceback
    assert got.maxrss_mb < BOMB_RSS_MB


def test_a_closed_bag_with_no_messages_is_empty_not_damaged(tmp_path: Path) -> None:
    """rosbags writes an empty bag whose index starts exactly at the end of the file."""
    from rosbags.rosbag1 import Writer

    from uuvlab.logs import open_log

    bag = tmp_path / "empty.bag"
    with Writer(bag):
        pass
    log = open_log(bag, cache=False)
    codes = [i.code for i in log.issues]
    assert "no-messages" in codes and "index-damaged" not in codes
    assert log.meta.message_count == 0
