"""The log cache: a second open gives the same MissionLog without reading the log; damage is rebuilt."""

from __future__ import annotations

import hashlib
import os

import numpy as np
import pytest

import uuvlab.logs.open as opener
from uuvlab.logs import columns, open_log, parse_map
from uuvlab.logs.cache import cache_dir
from uuvlab.logs.writers import write_log
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario


@pytest.fixture()
def log_path(tmp_path, monkeypatch):
    monkeypatch.setenv("UUVLAB_CACHE_DIR", str(tmp_path / "cache"))
    run = simulate(get_scenario("pool-case-1"), seed=4, duration_s=3.0)
    return write_log(run.records, tmp_path / "run.mcap", "mcap")


def _same(a, b):
    assert a.meta == b.meta
    for t in columns.TABLES:
        assert getattr(a, t).equals(getattr(b, t)), t
        assert list(getattr(a, t).dtypes) == list(getattr(b, t).dtypes), t
    assert a.issues == b.issues and a.config_json == b.config_json
    assert a.signal_map == b.signal_map and a.software_version == b.software_version


def _entries():
    return [e for e in cache_dir().iterdir() if e.name != "digests"]


def _no_reading(*args, **kwargs):
    raise AssertionError("the log was read although a cache entry exists")


def test_second_open_comes_from_the_cache(log_path, monkeypatch):
    first = open_log(log_path)
    entries = _entries()
    assert len(entries) == 1 and (entries[0] / "meta.json").is_file()
    monkeypatch.setattr(opener, "build_mission", _no_reading)
    second = open_log(log_path)
    _same(first, second)
    assert second.controller_config() == first.controller_config()


def test_cache_false_neither_reads_nor_writes_it(log_path):
    open_log(log_path, cache=False)
    assert not cache_dir().exists() or not list(cache_dir().iterdir())  # not even a digest


@pytest.mark.parametrize("damage", ["truncate_table", "bad_json", "drop_file", "wrong_columns"])
def test_damaged_entry_is_discarded_and_rebuilt(log_path, damage):
    fresh = open_log(log_path, cache=False)
    open_log(log_path)
    entry = _entries()[0]
    if damage == "truncate_table":
        f = entry / "heading.arrow"
        f.write_bytes(f.read_bytes()[:50])
    elif damage == "bad_json":
        (entry / "meta.json").write_text("{not json")
    elif damage == "drop_file":
        (entry / "plan.arrow").unlink()
    else:
        import pyarrow as pa
        import pyarrow.feather as feather

        feather.write_feather(pa.table({"x": [1, 2]}), entry / "ranges.arrow", compression="uncompressed")
    again = open_log(log_path)
    _same(fresh, again)
    # rebuilt: a third open is served from a valid entry again
    assert (entry / "heading.arrow").stat().st_size > 50
    _same(fresh, open_log(log_path))


def test_another_topic_map_is_another_entry(log_path):
    open_log(log_path)
    m = parse_map('[heading]\ntopic = "/compass/heading"\nfield = "heading_deg"\n')
    only = open_log(log_path, m)
    assert len(_entries()) == 2
    assert only.plan.empty and not open_log(log_path).plan.empty


def test_a_rewritten_log_is_hashed_and_read_again(log_path, tmp_path):
    from uuvlab.logs.writers import write_log as _write

    first = open_log(log_path)
    # the same path rewritten with another run: a new ctime, so it is hashed again
    other = simulate(get_scenario("pool-case-2"), seed=9, duration_s=3.0)
    tmp = _write(other.records, tmp_path / "other.mcap", "mcap")
    log_path.write_bytes(tmp.read_bytes())
    second = open_log(log_path)
    assert second.meta.sha256 != first.meta.sha256
    assert not second.heading.equals(first.heading)
    assert second.meta.sha256 == open_log(log_path, cache=False).meta.sha256


def _counting_sha256(monkeypatch):
    calls = []
    real = opener.sha256_of

    def counting(p):
        calls.append(p)
        return real(p)

    monkeypatch.setattr(opener, "sha256_of", counting)
    return calls


def test_reopen_in_one_process_hashes_the_log_once(log_path, monkeypatch):
    calls = _counting_sha256(monkeypatch)
    first = open_log(log_path)
    again = open_log(log_path)
    assert len(calls) == 1
    assert again.meta.sha256 == first.meta.sha256 == hashlib.sha256(log_path.read_bytes()).hexdigest()


def test_a_changed_log_is_hashed_again(log_path, monkeypatch):
    calls = _counting_sha256(monkeypatch)
    open_log(log_path)
    st = log_path.stat()
    data = bytearray(log_path.read_bytes())
    data[-20] ^= 0xFF  # same size, and the mtime put back: only the ctime tells
    log_path.write_bytes(bytes(data))
    os.utime(log_path, ns=(st.st_atime_ns, st.st_mtime_ns))
    got = open_log(log_path)
    assert len(calls) == 2
    assert got.meta.sha256 == hashlib.sha256(bytes(data)).hexdigest()


def test_cached_tables_are_views_of_the_entry(log_path):
    """The reopened numeric columns are not copied out of the mapped entry files (read-only views of them)."""
    open_log(log_path)
    again = open_log(log_path)
    col = again.heading["heading_deg"].to_numpy()
    assert not col.flags.writeable and not col.flags.owndata
    assert np.array_equal(col, open_log(log_path, cache=False).heading["heading_deg"].to_numpy())
