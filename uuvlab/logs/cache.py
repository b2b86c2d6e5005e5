"""Cache of decoded MissionLogs (Arrow IPC files, memory-mapped), keyed by the log's sha256 and the topic map.

Location: ``$UUVLAB_CACHE_DIR``, else ``$XDG_CACHE_HOME/uuvlab``, else
``~/.cache/uuvlab``. An entry is a folder ``<key>/`` holding one Arrow IPC
file (uncompressed) per table, ``meta.json`` and ``digests.json`` (the
CRC-32 of each of the others). It is written under a temporary name and
renamed into place, so a reader never sees half an entry.

Arrow IPC rather than Parquet (issue 15, measured by ``bench/ingest.py``):
an uncompressed IPC file is the table's memory layout, so ``load`` maps it
and the DataFrame's numeric columns are views of the mapped file (no decode,
no copy); Parquet must decompress and decode every page (5x the CPU on a
one-hour log's entry). The price is disk: the entry is the tables' size
(~39 MB for a one-hour log) rather than ~18 MB.

``load`` maps every file of an entry once, checks its digest and parses the
checked bytes, so a flipped byte in a table file or an edited ``meta.json``
is never served: anything wrong with an entry (a digest that differs, a
missing file, bad JSON, wrong columns or dtypes, another key) makes ``load``
discard it (one INFO line on the ``uuvlab.logs.cache`` logger) and return
None, and the log is read again. The log's own identity (its sha256) is
never taken from the cache: the caller hashes the log file and passes the
digest in; the entry only has to agree with it. Within one process the
digest of a file already hashed is known by its inode, size, mtime and
ctime (``known_sha256``), never from disk.

CRC-32 (zlib) rather than BLAKE2b: the digests guard against damage (a
flipped byte, a truncated file), not against someone who can rewrite
``digests.json`` itself, which no digest kept beside the files can; CRC-32
catches every burst of up to 32 flipped bits and runs at 2.5x BLAKE2b's speed
(18 ms rather than 46 ms of CPU over a one-hour log's 39 MB).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
import shutil
import tempfile
import zlib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import pyarrow as pa
import pyarrow.ipc as ipc

from . import columns
from .errors import PathLike
from .issues import LogIssue
from .model import LogMeta, MissionLog, TopicInfo, column_dtype
from .topicmap import TopicMap, parse_map

if TYPE_CHECKING:
    import pandas as pd

#: bump when the decoded content of a log (or the entry layout) would change
CACHE_VERSION = 6
#: the entry's list of file digests
DIGESTS = "digests.json"
DIGEST_ALGORITHM = "crc32"
#: a table's file in an entry
TABLE_SUFFIX = ".arrow"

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


def file_digest(data: bytes | memoryview | pa.Buffer) -> str:
    """The digest an entry records for one of its files (CRC-32, 8 hex digits)."""
    return f"{zlib.crc32(data):08x}"


def entry_files() -> tuple[str, ...]:
    """The files of an entry that ``digests.json`` covers."""
    return ("meta.json", *(f"{name}{TABLE_SUFFIX}" for name in columns.TABLES))


def _mapped(path: Path) -> pa.Buffer:
    """The file's bytes as a buffer over its memory map (nothing copied; empty files read plainly)."""
    if path.stat().st_size == 0:
        return pa.py_buffer(b"")
    with pa.memory_map(str(path), "r") as f:
        return f.read_buffer()


def _read_entry(entry: Path, verify: bool) -> dict[str, pa.Buffer]:
    """Every file of an entry, mapped once; with ``verify`` each checked against ``digests.json``."""
    blobs = {name: _mapped(entry / name) for name in entry_files()}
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


#: the Arrow type each column dtype is stored as (``pa.Table.from_pandas`` of a MissionLog table)
_ARROW_TYPES = {"float64": pa.float64(), "int64": pa.int64(), "bool": pa.bool_(), "str": pa.large_string()}


def _checked_arrow(name: str, data: pa.Buffer) -> pa.Table:
    """The Arrow table of a table file, checked before any of it is used (else ValueError).

    A digest only says the bytes are the ones written; an entry rewritten with its digests
    recomputed passes it. So the file is never trusted for memory safety: its columns and
    their Arrow types must be the schema's, with no pandas metadata (which could rebuild any
    index), and ``validate(full=True)`` checks every buffer's lengths and offsets. Without it
    a changed offset made ``to_pandas`` read outside the map (the process died, exit 139).
    """
    table = ipc.open_file(data).read_all()
    cols = columns.TABLES[name]
    if tuple(table.schema.names) != cols:
        raise ValueError(f"{name}: columns differ")
    for c, f in zip(cols, table.schema):
        if f.type != _ARROW_TYPES.get(column_dtype(c)):
            raise ValueError(f"{name}.{c}: Arrow type {f.type}")
    table.validate(full=True)
    return table.replace_schema_metadata(None)


def _table(name: str, data: pa.Buffer) -> pd.DataFrame:
    """A table from its checked Arrow IPC bytes, with the schema's columns and dtypes (else ValueError).

    ``split_blocks``: one block per column, so the numeric columns stay views of the mapped file.
    """
    table = _checked_arrow(name, data)
    df: pd.DataFrame = table.to_pandas(split_blocks=True)
    cols = columns.TABLES[name]
    if tuple(df.columns) != cols or len(df) != table.num_rows:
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
        doc = json.loads(blobs["meta.json"].to_pybytes().decode("utf-8"))
        if doc.get("key") != key or doc.get("version") != CACHE_VERSION:
            raise ValueError("key or version differs")
        m = doc["meta"]
        topics = tuple(TopicInfo(**t) for t in m["topics"])
        meta = LogMeta(**{**m, "path": str(path), "sha256": sha256, "topics": topics})
        tables = {name: _table(name, blobs[f"{name}{TABLE_SUFFIX}"]) for name in columns.TABLES}
        smap = parse_map(doc["signal_map"], entry / "meta.json")
        smap = TopicMap(smap.sources, tuple(doc["guessed"]), tuple(doc["missing"]))
        issues = [LogIssue(**i) for i in doc["issues"]]
        return MissionLog(meta, tables, issues, doc["config_json"], smap)
    except Exception as err:  # noqa: BLE001 - a damaged entry is never trusted, whatever is wrong with it
        _log.info("cache entry %s for %s discarded (%s: %s); reading the log again", key, path, type(err).__name__, err)
        shutil.rmtree(entry, ignore_errors=True)
        return None


def _ipc_bytes(table: pa.Table) -> bytes:
    sink = pa.BufferOutputStream()
    with ipc.new_file(sink, table.schema) as writer:  # uncompressed: read back by mapping it
        writer.write_table(table)
    return bytes(sink.getvalue().to_pybytes())


def _entry_blobs(key: str, log: MissionLog) -> dict[str, bytes]:
    """The files of the entry for ``log`` (meta.json and one Arrow IPC file per table)."""
    blobs = {
        f"{name}{TABLE_SUFFIX}": _ipc_bytes(pa.Table.from_pandas(df, preserve_index=False))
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


#: (device, inode, size, mtime_ns, ctime_ns) of a log this process hashed (a folder: of each file too) -> its sha256
_KNOWN: dict[tuple[object, ...], str] = {}
_KNOWN_MAX = 4096


def _stat_key(path: Path) -> tuple[object, ...] | None:
    """A file's (device, inode, size, mtime_ns, ctime_ns); a folder's, with every file's under it."""
    try:
        st = path.stat()
        key: tuple[object, ...] = (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns)
        if path.is_dir():  # its digest covers its files' names and bytes (``open.sha256_of``)
            for f in sorted(x for x in path.rglob("*") if x.is_file()):
                fs = f.stat()
                key += (str(f.relative_to(path)), fs.st_dev, fs.st_ino, fs.st_size, fs.st_mtime_ns, fs.st_ctime_ns)
    except OSError:
        return None
    return key


def file_sha256(path: Path, compute: Callable[[Path], str]) -> str:
    """The sha256 of the log ``path`` (a file or folder): ``compute(path)``, or what it gave earlier in this process.

    Known by the file's inode, size, mtime and ctime, and kept in memory only
    (D10: a log's digest is never taken from disk). ctime changes with any
    write or metadata change and a user cannot set it back, so a changed file
    is hashed again; a file that changed while it was hashed is not remembered.
    """
    before = _stat_key(path)
    if before is not None and before in _KNOWN:
        return _KNOWN[before]
    sha = compute(path)
    if before is not None and _stat_key(path) == before:
        if len(_KNOWN) >= _KNOWN_MAX:
            _KNOWN.clear()
        _KNOWN[before] = sha
    return sha
