"""Damaged DataFlash and tlog files: what came before the damage with an issue, or one LogError; never a hang.

Each file is made in tmp_path from a hand-made log (tests/logs/test_ardupilot_files.py) or a
copy of the real ArduSub logs, then opened in a bounded child (``open_bounded``).
"""

from __future__ import annotations

import random
from pathlib import Path

import pytest

from ..paths import DATA
from ..test_ardupilot_files import dataflash_bytes, heading_hold_bin, heading_hold_tlog
from .bounded import cli_bounded, open_bounded

REAL = {"BIN": DATA / "ardusub" / "small.BIN", "tlog": DATA / "ardusub" / "small.tlog"}


def _made(tmp_path: Path, ext: str) -> bytes:
    make = heading_hold_bin if ext == "BIN" else heading_hold_tlog
    return make(tmp_path / f"source.{ext}").read_bytes()


def _write(tmp_path: Path, ext: str, data: bytes) -> Path:
    p = tmp_path / f"damaged.{ext}"
    p.write_bytes(data)
    return p


@pytest.mark.parametrize("ext", ["BIN", "tlog"])
def test_truncated_keeps_the_prefix_and_says_salvaged(tmp_path: Path, ext: str) -> None:
    whole = _made(tmp_path, ext)
    cut = len(whole) * 2 // 3 + 5  # mid-record
    out = open_bounded(_write(tmp_path, ext, whole[:cut]))
    assert out.outcome == "ok", out
    assert "salvaged" in out.codes()
    assert 0 < out.rows["heading"] < 200 if ext == "BIN" else 0 < out.rows["heading"] < 100


@pytest.mark.parametrize("ext", ["BIN", "tlog"])
def test_garbage_after_a_valid_prefix(tmp_path: Path, ext: str) -> None:
    whole = _made(tmp_path, ext)
    rng = random.Random(14)
    half = len(whole) // 2
    out = open_bounded(_write(tmp_path, ext, whole[:half] + bytes(rng.randrange(256) for _ in range(20_000))))
    assert out.outcome == "ok", out
    assert out.rows["heading"] > 0
    assert {"salvaged", "bad-data"} & set(out.codes()), out.codes()


@pytest.mark.parametrize("ext", ["BIN", "tlog"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_flipped_bytes_in_the_real_logs(tmp_path: Path, ext: str, seed: int) -> None:
    data = bytearray(REAL[ext].read_bytes())
    rng = random.Random(seed)
    for _ in range(60):
        data[rng.randrange(len(data))] ^= 0xFF
    out = open_bounded(_write(tmp_path, ext, bytes(data)))
    assert out.outcome in ("ok", "error"), out
    if out.outcome == "error":
        assert out.log_error and "\n" not in out.message, out
    else:
        assert out.rows["heading"] > 0


@pytest.mark.parametrize(
    "what,data",
    [
        ("only format records", dataflash_bytes([])),
        ("one header byte pair", b"\xa3\x95\x80" + bytes(20)),
        ("a tlog head and nothing", (1_700_000_000_000_000).to_bytes(8, "big") + b"\xfd\x09"),
    ],
)
def test_nothing_readable_is_one_log_error(tmp_path: Path, what: str, data: bytes) -> None:
    ext = "tlog" if what.startswith("a tlog") else "BIN"
    out = open_bounded(_write(tmp_path, ext, data))
    assert out.outcome == "error" and out.log_error, (what, out)
    assert str(tmp_path) in out.message and "\n" not in out.message


def test_cli_inspect_of_a_damaged_dataflash_is_one_line_or_a_report(tmp_path: Path) -> None:
    whole = _made(tmp_path, "BIN")
    p = _write(tmp_path, "BIN", whole[: len(whole) // 2 + 3])
    done = cli_bounded(["inspect", str(p), "--no-cache"])
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr[-2000:]
    assert "salvaged" in done.stdout
    bad = _write(tmp_path, "tlog", (1_700_000_000_000_000).to_bytes(8, "big") + b"\xfe\x00")
    done = cli_bounded(["inspect", str(bad), "--no-cache"])
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and "Traceback" not in done.stderr, done.stderr


@pytest.mark.parametrize("ext", ["BIN", "tlog"])
def test_one_wild_time_does_not_stretch_the_log(tmp_path: Path, ext: str) -> None:
    """A record whose time field is damaged (decades away) takes the previous record's time: the axis keeps its span."""
    import struct

    from ..test_ardupilot_files import T0_US, att

    whole = bytearray(_made(tmp_path, ext))
    if ext == "BIN":
        rec = att(5_000_000 + 50 * 100_000, 359.0, 0.0)  # the 51st ATT record, as written
        at = bytes(whole).index(rec)
        whole[at + 3 : at + 11] = struct.pack("<Q", 10**15)  # TimeUS: 31 years
    else:
        stamp = struct.pack(">Q", T0_US + 1_000_000 + 25 * 200_000 + 500)  # the 51st ATTITUDE's receive time
        at = bytes(whole).index(stamp)
        whole[at : at + 8] = struct.pack(">Q", T0_US + 10**15)
    path = _write(tmp_path, ext, bytes(whole))
    out = open_bounded(path)
    assert out.outcome == "ok", out
    assert any(code == "bad-data" and "damaged" in msg for code, msg, *_ in out.issues), out.issues
    from uuvlab.logs import open_log

    log = open_log(path, cache=False)  # bounded above: safe to open here for its time span
    assert log.meta.duration_s < 30 and log.heading.t_s.max() <= log.meta.duration_s


@pytest.mark.parametrize("ext", ["BIN", "tlog"])
@pytest.mark.parametrize("seed", [11, 12, 13])
def test_cut_or_spliced_anywhere_in_the_real_logs(tmp_path: Path, ext: str, seed: int) -> None:
    """Cut at a random byte, or random bytes spliced in at one: a log with an issue, or one LogError line."""
    data = REAL[ext].read_bytes()
    rng = random.Random(seed)
    at = rng.randrange(len(data))
    damaged = data[:at] if seed % 2 else data[:at] + bytes(rng.randrange(256) for _ in range(4000)) + data[at:]
    out = open_bounded(_write(tmp_path, ext, damaged))
    assert out.outcome in ("ok", "error"), out
    if out.outcome == "error":
        assert out.log_error and "\n" not in out.message, out
    else:
        assert {"salvaged", "bad-data"} & set(out.codes()) or at > len(data) - 64, out.codes()
