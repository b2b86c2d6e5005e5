"""D10: a damaged cache entry is never served, and the log's sha256 never comes from the cache.

Each case opens a dataset log with the cache on (a private ``UUVLAB_CACHE_DIR``),
damages the entry the way the hostile-input issue did (bytes flipped inside a
column's data buffer found through the Arrow IPC file's own metadata, another valid
``message_count`` in meta.json, one hex digit of a recorded digest), and opens
the log again: the damage must be detected (the log is read again), the tables
must equal a fresh uncached read, and the sha256 must be hashlib's of the file.
"""

from __future__ import annotations

import hashlib
import json
import logging
import shutil
from pathlib import Path

import pyarrow as pa
import pyarrow.ipc as ipc
import pytest

import uuvlab.logs.open as opener
from uuvlab.logs import columns, open_log
from uuvlab.logs.cache import DIGESTS, cache_dir, file_digest
from uuvlab.logs.model import MissionLog

REPO = Path(__file__).resolve().parents[3]
LOGS = {"mcap": REPO / "datasets" / "paper" / "case-2.mcap", "ros1": REPO / "datasets" / "paper" / "case-1.bag"}


@pytest.fixture(params=sorted(LOGS))
def log_path(request: pytest.FixtureRequest, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("UUVLAB_CACHE_DIR", str(tmp_path / "cache"))
    src = LOGS[request.param]
    return Path(shutil.copy(src, tmp_path / src.name))


class _Reads:
    """Counts how often the log itself is read (not served from the cache)."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.count = 0
        real = opener.build_mission

        def counting(*args: object, **kwargs: object) -> object:
            self.count += 1
            return real(*args, **kwargs)

        monkeypatch.setattr(opener, "build_mission", counting)


def _file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _entry() -> Path:
    entries = [e for e in cache_dir().iterdir() if not e.name.startswith(".") and e.is_dir() and e.name != "digests"]
    assert len(entries) == 1, entries
    return entries[0]


def _same_as_fresh(log_path: Path, got: MissionLog) -> None:
    fresh = open_log(log_path, cache=False)
    assert got.meta == fresh.meta
    for t in columns.TABLES:
        a, b = getattr(got, t), getattr(fresh, t)
        assert a.equals(b) and list(a.dtypes) == list(b.dtypes), t
    assert got.issues == fresh.issues and got.config_json == fresh.config_json
    assert got.meta.sha256 == _file_sha256(log_path)


def _data_offsets(arrow: Path, column: str) -> tuple[int, int]:
    """Start and end in the file of ``column``'s values buffer in the first record batch (from the file itself)."""
    data = arrow.read_bytes()
    batch = ipc.open_file(pa.py_buffer(data)).get_batch(0)
    values = batch.column(batch.schema.get_field_index(column)).buffers()[-1]
    start = bytes(data).find(values.to_pybytes())
    assert start > 0 and values.size > 16
    return start, start + values.size


def _reopen_detects(log_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture) -> None:
    """The damaged entry is discarded (the log read again, an INFO line, no error) and rebuilt."""
    reads = _Reads(monkeypatch)
    with caplog.at_level(logging.INFO, logger="uuvlab.logs.cache"):
        again = open_log(log_path)
    assert reads.count == 1, "a damaged entry was served"
    assert any("discarded" in r.getMessage() for r in caplog.records)
    _same_as_fresh(log_path, again)  # (reads the log once more, uncached)
    before = reads.count
    third = open_log(log_path)  # the rebuilt entry is valid and served
    assert reads.count == before
    _same_as_fresh(log_path, third)


@pytest.mark.parametrize("where", [0.25, 0.5, 0.9])
def test_flipped_bytes_in_a_table_data_buffer(log_path, monkeypatch, caplog, where: float) -> None:
    open_log(log_path)
    f = _entry() / "heading.arrow"
    page, end = _data_offsets(f, "t_s")
    data = bytearray(f.read_bytes())
    at = page + 8 + int((end - page - 8) * where)  # inside the values: the file still parses
    assert page < at < end
    data[at] ^= 0x01
    f.write_bytes(bytes(data))
    _reopen_detects(log_path, monkeypatch, caplog)


def test_another_valid_message_count_in_meta_json(log_path, monkeypatch, caplog) -> None:
    first = open_log(log_path)
    meta = _entry() / "meta.json"
    doc = json.loads(meta.read_text())
    doc["meta"]["message_count"] = first.meta.message_count + 1
    meta.write_text(json.dumps(doc))
    _reopen_detects(log_path, monkeypatch, caplog)


def test_one_hex_digit_of_a_recorded_file_digest(log_path, monkeypatch, caplog) -> None:
    open_log(log_path)
    f = _entry() / DIGESTS
    doc = json.loads(f.read_text())
    d = doc["files"]["control.arrow"]
    doc["files"]["control.arrow"] = ("1" if d[0] != "1" else "2") + d[1:]
    f.write_text(json.dumps(doc))
    _reopen_detects(log_path, monkeypatch, caplog)


def test_an_entry_without_digests_is_not_trusted(log_path, monkeypatch, caplog) -> None:
    open_log(log_path)
    (_entry() / DIGESTS).unlink()
    _reopen_detects(log_path, monkeypatch, caplog)


def test_the_sha256_comes_from_the_file_even_from_a_consistent_forged_entry(log_path, monkeypatch) -> None:
    # meta.json's sha256 changed by one hex digit AND its digest recorded anew: the entry
    # checks out, but the log's identity is still hashlib's of the file.
    open_log(log_path)
    entry = _entry()
    doc = json.loads((entry / "meta.json").read_text())
    s = doc["meta"]["sha256"]
    doc["meta"]["sha256"] = ("0" if s[0] != "0" else "1") + s[1:]
    (entry / "meta.json").write_text(json.dumps(doc))
    digests = json.loads((entry / DIGESTS).read_text())
    digests["files"]["meta.json"] = file_digest((entry / "meta.json").read_bytes())
    (entry / DIGESTS).write_text(json.dumps(digests))
    reads = _Reads(monkeypatch)
    again = open_log(log_path)
    assert reads.count == 0  # served (the entry is consistent) ...
    assert again.meta.sha256 == _file_sha256(log_path)  # ... but not its idea of the sha256


def test_a_remembered_digest_of_an_older_uuvlab_is_ignored(log_path, monkeypatch) -> None:
    # uuvlab before D10 kept "stat digest" per path under digests/ and trusted it as the log's
    # sha256 (one changed hex digit came back as the identity). Such a record is ignored.
    first = open_log(log_path)
    st = log_path.stat()
    wrong = ("f" if first.meta.sha256[0] != "f" else "e") + first.meta.sha256[1:]
    record = cache_dir() / "digests" / hashlib.sha256(str(log_path.resolve()).encode()).hexdigest()
    record.parent.mkdir(parents=True, exist_ok=True)
    record.write_text(f"{st.st_dev}:{st.st_ino}:{st.st_size}:{st.st_mtime_ns}:{st.st_ctime_ns} {wrong}")
    again = open_log(log_path)
    assert again.meta.sha256 == _file_sha256(log_path) == first.meta.sha256
    _same_as_fresh(log_path, again)


def test_a_digest_handed_in_is_used(log_path, monkeypatch) -> None:
    # The campaign worker hashes the file itself (its skip check) and hands the digest in.
    open_log(log_path)
    sha = _file_sha256(log_path)
    reads = _Reads(monkeypatch)
    assert open_log(log_path, sha256=sha).meta.sha256 == sha and reads.count == 0
