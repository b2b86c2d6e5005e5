"""Parquet cache of decoded MissionLogs, keyed by the log's sha256 and the topic map.

Location: ``$UUVLAB_CACHE_DIR``, else ``$XDG_CACHE_HOME/uuvlab``, else
``~/.cache/uuvlab``. An entry is a folder ``<key>/`` holding one Parquet
file per table, ``meta.json`` and ``digests.json`` (the BLAKE2b-128 digest of
each of the others). It is written under a temporary name and renamed into
place, so a reader never sees half an entry.

``load`` reads every file of an entry once, checks its digest and parses the
checked bytes, so a flipped byte in a Parquet page or an edited ``meta.json``
is never served: anything wrong with an entry (a digest that differs, a
missing file, bad JSON, wrong columns or dtypes, another key) makes ``load``
discard it (one INFO line on the ``uuvlab.logs.cache`` logger) and return
None, and the log is read again. The log's own identity (its sha256) is
never taken from the cache: the caller hashes the log file and passes the
digest in; the entry only has to agree with it.

BLAKE2b (hashlib) rather than xxhash: it is in the standard library (xxhash
is no dependency of uuvlab) and hashes ~1 GB/s, a few milliseconds for the
entry of a one-hour log (``bench/ingest.py`` prints the cost).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import pyarrow as pa
import pyarrow.parquet as pq

from . import columns
from .errors import PathLike
from .issues import LogIssue
from .model import LogMeta, MissionLog, TopicInfo, column_dtype
from .topicmap import TopicMap, parse_map

if TYPE_CHECKING:
    import pandas as pd

#: bump when the decoded content of a log (or the entry layout) would change
CACHE_VERSION = 3
#: the entry's list of file digests
DIGESTS = "digests.json"
DIGEST_ALGORITHM = "blake2b-128"

_log = logging.getLogger(__name__)


def cache_dir() -> Path:
    """The cache folder (not created)."""
    env = os.environ.get("UUVLAB_CACHE_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "uuvlab"


def cache_key(sha256: str, topic_map: TopicMap | None, msg_dirs: Sequence[PathLike] = ()) -> str:
    """The entry name for a log digest read with a map (None = the default/guessed map)."""
    from uuvlab.onboard import __version__

    h = hashlib.sha256()
    h.update(f"v{CACHE_VERSION}|{__version__}|{sha256}|".encode())
    h.update((topic_map.key() if topic_map is not None else "<default>").encode())
    for d in msg_dirs:
        h.update(b"|" + str(Path(d).resolve()).encode())
    return h.hexdigest()[:40]


def file_digest(data: bytes) -> str:
    """The digest an entry records for one of its files (BLAKE2b, 128 bits, hex)."""
    return hashlib.blake2b(data, digest_size=16).hexdigest()


def entry_files() -> tuple[str, ...]:
    """The files of an entry that ``digests.json`` covers."""
    return ("meta.json", *(f"{name}.parquet" for name in columns.TABLES))


def _read_entry(entry: Path, verify: bool) -> dict[str, bytes]:
    """Every file of an entry, read once; with ``verify`` each checked against ``digests.json``."""
    blobs = {name: (entry / name).read_bytes() for name in entry_files()}
    if not verify:
        return blobs
    doc = json.loads((entry / DIGESTS).read_text(encoding="utf-8"))
    if doc.get("algorithm") != DIGEST_ALGORITHM:
        raise ValueError(f"{DIGESTS}: algorithm {doc.get('algorithm')!r}")
    recorded = doc["files"]
    for name, data in blobs.items():
        if recorded.get(name) != file_digest(data):
            raise ValueError(f"{name}: digest differs from {DIGESTS}")
    return blobs


def _table(name: str, data: bytes) -> pd.DataFrame:
    """A table from its checked Parquet bytes, with the schema's columns and dtypes (else ValueError)."""
    df: pd.DataFrame = pq.read_table(pa.BufferReader(data)).to_pandas()
    cols = columns.TABLES[name]
    if tuple(df.columns) != cols:
        raise ValueError(f"{name}: columns differ")
    for c in cols:
        if str(df[c].dtype) != column_dtype(c):
            raise ValueError(f"{name}.{c}: dtype {df[c].dtype}")
    return df


def load(key: str, path: Path, *, sha256: str, verify: bool = True) -> MissionLog | None:
    """The cached MissionLog for ``key``, or None (absent or damaged: then removed).

    ``sha256`` is the log's digest as the caller computed it from the file;
    the MissionLog carries it (never a digest stored in the entry).
    ``verify=False`` skips the digest check (only for measuring its cost).
    """
    entry = cache_dir() / key
    if not entry.is_dir():
        return None
    try:
        blobs = _read_entry(entry, verify)
        doc = json.loads(blobs["meta.json"].decode("utf-8"))
        if doc.get("key") != key or doc.get("version") != CACHE_VERSION:
            raise ValueError("key or version differs")
        m = doc["meta"]
        topics = tuple(TopicInfo(**t) for t in m["topics"])
        meta = LogMeta(**{**m, "path": str(path), "sha256": sha256, "topics": topics})
        tables = {name: _table(name, blobs[f"{name}.parquet"]) for name in columns.TABLES}
        smap = parse_map(doc["signal_map"], entry / "meta.json")
        smap = TopicMap(smap.sources, tuple(doc["guessed"]), tuple(doc["missing"]))
        issues = [LogIssue(**i) for i in doc["issues"]]
        return MissionLog(meta, tables, issues, doc["config_json"], smap)
    except Exception as err:  # noqa: BLE001 - a damaged entry is never trusted, whatever is wrong with it
        _log.info("cache entry %s for %s discarded (%s: %s); reading the log again", key, path, type(err).__name__, err)
        shutil.rmtree(entry, ignore_errors=True)
        return None


def _parquet_bytes(table: pa.Table) -> bytes:
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, compression="lz4")  # fastest to read back
    return bytes(sink.getvalue().to_pybytes())


def _entry_blobs(key: str, log: MissionLog) -> dict[str, bytes]:
    """The files of the entry for ``log`` (meta.json and one Parquet file per table)."""
    blobs = {
        f"{name}.parquet": _parquet_bytes(pa.Table.from_pandas(df, preserve_index=False))
        for name, df in log.tables.items()
    }
    doc = {
        "key": key,
        "version": CACHE_VERSION,
        "meta": dataclasses.asdict(log.meta),
        "issues": [dataclasses.asdict(i) for i in log.issues],
        "config_json": log.config_json,
        "signal_map": log.signal_map.to_toml(),
        "guessed": list(log.signal_map.guessed),
        "missing": list(log.signal_map.missing),
    }
    blobs["meta.json"] = json.dumps(doc).encode("utf-8")
    return blobs


def store(key: str, log: MissionLog) -> None:
    """Write ``log`` under ``key`` with its files' digests (atomically; errors only lose the cache)."""
    root = cache_dir()
    try:
        root.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{key}.", dir=root))
    except OSError:
        return
    try:
        blobs = _entry_blobs(key, log)
        for name, data in blobs.items():
            (tmp / name).write_bytes(data)
        digests = {"algorithm": DIGEST_ALGORITHM, "files": {n: file_digest(d) for n, d in blobs.items()}}
        (tmp / DIGESTS).write_text(json.dumps(digests, sort_keys=True), encoding="utf-8")
        os.replace(tmp, root / key)
    except OSError:  # a full disk, or another process stored it first
        shutil.rmtree(tmp, ignore_errors=True)
