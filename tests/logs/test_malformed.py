"""Damaged inputs made from valid logs of each format: a LogError or a result with an issue.

Never another exception, never a hang (every case under a timeout), never a
damaged log that silently reads as complete. The one thing no reader can
see is a flipped byte inside a message's payload in a format without
checksums (ROS 1, sqlite3): there the test only asks for no crash.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from uuvlab.logs import columns, open_log
from uuvlab.logs.errors import LogError
from uuvlab.logs.writers import write_log
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario

REPO = Path(__file__).resolve().parents[2]
# (writer format, compression, name of the damaged file inside a folder log or None)
SOURCES = [
    ("ros1", None),
    ("ros1", "bz2"),
    ("ros1", "lz4"),
    ("mcap", None),
    ("mcap", "zstd"),
    ("mcap-ros1", "lz4"),
    ("ros2-mcap", None),
    ("ros2-sqlite3", None),
]
DAMAGES = ["empty", "trunc10", "trunc50", "trunc99", "minus1", "zero4k", "flip_head", "flip_mid", "flip_tail"]
CHECKSUMMED = {"mcap", "mcap-ros1", "ros2-mcap"}  # MCAP chunks carry CRCs


@pytest.fixture(scope="module")
def originals(tmp_path_factory):
    run = simulate(get_scenario("pool-case-2"), seed=5, duration_s=6.0)
    d = tmp_path_factory.mktemp("valid")
    out = {}
    for fmt, comp in SOURCES:
        p = write_log(run.records, d / f"{fmt}-{comp}", fmt, compression=comp)
        out[(fmt, comp)] = (p, open_log(p, cache=False))
    return out


def _storage(path: Path) -> Path:
    """The file to damage: the log itself, or the storage file inside a rosbag2 folder."""
    if path.is_dir():
        files = [f for f in path.iterdir() if f.suffix in (".db3", ".mcap")]
        assert len(files) == 1
        return files[0]
    return path


def _damage(f: Path, how: str) -> None:
    data = bytearray(f.read_bytes())
    n = len(data)
    if how == "empty":
        data = bytearray()
    elif how == "trunc10":
        data = data[:10]
    elif how == "trunc50":
        data = data[: n // 2]
    elif how == "trunc99":
        data = data[: n * 99 // 100]
    elif how == "minus1":
        data = data[:-1]
    elif how == "zero4k":
        start = (n // 2) // 4096 * 4096
        data[start : start + 4096] = bytes(len(data[start : start + 4096]))
    else:
        at = {"flip_head": 20, "flip_mid": n // 2, "flip_tail": n - 40}[how]
        for i in range(at, min(at + 16, n)):
            data[i] ^= 0xFF
    f.write_bytes(bytes(data))


def _same(a, b) -> bool:
    return a.meta.message_count == b.meta.message_count and all(
        getattr(a, t).equals(getattr(b, t)) for t in columns.TABLES
    )


def _check(path: Path, original, may_be_silent: bool) -> str:
    try:
        log = open_log(path, cache=False)
    except LogError as err:
        text = str(err)
        assert str(err.path) in text and err.problem and "\n" not in text
        return "error"
    real = [i for i in log.issues if i.code != "signal-missing"]
    if _same(log, original):
        return "unchanged"
    if not may_be_silent:
        assert real, f"{path}: damaged log read with no issue ({log.meta.message_count} messages)"
    return "issue" if real else "silent"


@pytest.mark.timeout(60)
@pytest.mark.parametrize("how", DAMAGES)
@pytest.mark.parametrize("fmt,comp", SOURCES, ids=[f"{f}-{c}" for f, c in SOURCES])
def test_damaged_log_gives_error_or_issue(originals, tmp_path, fmt, comp, how):
    src, original = originals[(fmt, comp)]
    dst = tmp_path / src.name
    (shutil.copytree if src.is_dir() else shutil.copy2)(src, dst)
    _damage(_storage(dst), how)
    silent_ok = how.startswith("flip") and fmt not in CHECKSUMMED
    outcome = _check(dst, original, silent_ok)
    if how in ("empty", "trunc10"):
        assert outcome == "error"


@pytest.mark.timeout(30)
def test_text_file_named_bag(tmp_path):
    p = tmp_path / "notes.bag"
    p.write_text("this is not a bag\n")
    with pytest.raises(LogError, match="notes.bag.*not a ROS 1 bag"):
        open_log(p, cache=False)


@pytest.mark.timeout(30)
def test_empty_and_missing_paths(tmp_path):
    (tmp_path / "e.mcap").write_bytes(b"")
    with pytest.raises(LogError, match="empty"):
        open_log(tmp_path / "e.mcap", cache=False)
    with pytest.raises(LogError, match="does not exist"):
        open_log(tmp_path / "nope.bag", cache=False)
    (tmp_path / "folder").mkdir()
    with pytest.raises(LogError, match="metadata.yaml"):
        open_log(tmp_path / "folder", cache=False)


def _killed(fmt: str, path: Path) -> None:
    """Start a real writer in a subprocess and SIGKILL it once it has flushed some messages."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen(
        [sys.executable, str(REPO / "tests" / "logs" / "killed_writer.py"), fmt, str(path)],
        stdout=subprocess.PIPE,
        env=env,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        assert line.strip() == "ready"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)


@pytest.mark.timeout(60)
def test_ros1_writer_killed_before_close(tmp_path):
    p = tmp_path / "killed.bag"
    _killed("ros1", p)
    log = open_log(p, cache=False)
    assert any(i.code == "unindexed" for i in log.issues)
    assert len(log.heading) > 300
    # the messages that made it are the first ones, in order, with their values
    assert log.heading["heading_deg"].tolist() == [float(i % 360) for i in range(len(log.heading))]


@pytest.mark.timeout(60)
def test_mcap_writer_killed_before_close(tmp_path):
    p = tmp_path / "killed.mcap"
    _killed("mcap", p)
    log = open_log(p, cache=False)
    assert any(i.code == "salvaged" for i in log.issues)
    assert 0 < len(log.heading) < 400
    assert log.heading["heading_deg"].tolist() == [float(i % 360) for i in range(len(log.heading))]


@pytest.mark.timeout(60)
def test_rosbag2_writer_killed_before_close(tmp_path):
    p = tmp_path / "killed"
    _killed("ros2-sqlite3", p)
    before = sorted(x.name for x in p.iterdir())
    log = open_log(p, cache=False)
    codes = {i.code for i in log.issues}
    assert "no-metadata" in codes
    assert "uncommitted" in codes or len(log.heading) > 0
    assert sorted(x.name for x in p.iterdir()) == before


@pytest.mark.timeout(60)
@pytest.mark.parametrize("fmt", ["mcap", "ros1"])
def test_truncated_multi_chunk_log_salvages_the_messages_before_the_cut(tmp_path, fmt):
    # the real writers with small chunks, closed properly; then the file loses its second half
    env = dict(os.environ, PYTHONPATH=str(REPO))
    p = tmp_path / f"full.{fmt}"
    subprocess.run(
        [sys.executable, str(REPO / "tests" / "logs" / "killed_writer.py"), fmt, str(p), "close"],
        check=True,
        env=env,
        cwd=REPO,
        timeout=60,
        capture_output=True,
    )
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    log = open_log(p, cache=False)
    salvaged = [i for i in log.issues if i.code in ("salvaged", "unindexed", "index-damaged")]
    assert salvaged, log.issues
    n = len(log.heading)
    assert 50 < n < 400
    assert log.heading["heading_deg"].tolist() == [float(i % 360) for i in range(n)]
