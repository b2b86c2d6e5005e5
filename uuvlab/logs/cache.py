"""Parquet cache of decoded MissionLogs, keyed by the log's sha256 and the topic map.

Location: ``$UUVLAB_CACHE_DIR``, else ``$XDG_CACHE_HOME/uuvlab``, else
``~/.cache/uuvlab``. An entry is a folder ``<key>/`` holding one Parquet
file per table and ``meta.json``; it is written under a temporary name and
renamed into place, so a reader never sees half an entry. Anything wrong
with an entry (missing file, bad JSON, wrong columns or dtypes, another key)
makes ``load`` discard it and return None: the log is then read again.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from . import columns
from .errors import PathLike
from .issues import LogIssue
from .model import LogMeta, MissionLog, TopicInfo, column_dtype
from .topicmap import TopicMap, parse_map

#: bump when the decoded content of a log would change
CACHE_VERSION = 2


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


def _stat_key(p: Path) -> str:
    st = p.stat()
    return f"{st.st_dev}:{st.st_ino}:{st.st_size}:{st.st_mtime_ns}:{st.st_ctime_ns}"


def known_digest(path: Path) -> str | None:
    """The sha256 recorded for ``path`` when its inode, size, mtime and ctime are unchanged."""
    try:
        f = cache_dir() / "digests" / hashlib.sha256(str(path.resolve()).encode()).hexdigest()
        stat_key, digest = f.read_text(encoding="utf-8").split()
        return digest if stat_key == _stat_key(path) and len(digest) == 64 else None
    except (OSError, ValueError):
        return None


def remember_digest(path: Path, digest: str) -> None:
    """Record ``path``'s sha256 with its stat (a changed file gets a new ctime, so it is re-hashed)."""
    try:
        d = cache_dir() / "digests"
        d.mkdir(parents=True, exist_ok=True)
        f = d / hashlib.sha256(str(path.resolve()).encode()).hexdigest()
        tmp = f.with_name(f.name + f".{os.getpid()}.tmp")
        tmp.write_text(f"{_stat_key(path)} {digest}", encoding="utf-8")
        os.replace(tmp, f)
    except OSError:
        return


def load(key: str, path: Path) -> MissionLog | None:
    """The cached MissionLog for ``key``, or None (absent or damaged: then removed)."""
    entry = cache_dir() / key
    if not entry.is_dir():
        return None
    try:
        doc = json.loads((entry / "meta.json").read_text(encoding="utf-8"))
        if doc.get("key") != key or doc.get("version") != CACHE_VERSION:
            raise ValueError("key or version differs")
        m = doc["meta"]
        meta = LogMeta(**{**m, "path": str(path), "topics": tuple(TopicInfo(**t) for t in m["topics"])})
        tables = {}
        for name, cols in columns.TABLES.items():
            df = pq.read_table(entry / f"{name}.parquet").to_pandas()
            if tuple(df.columns) != cols:
                raise ValueError(f"{name}: columns differ")
            for c in cols:
                if str(df[c].dtype) != column_dtype(c):
                    raise ValueError(f"{name}.{c}: dtype {df[c].dtype}")
            tables[name] = df
        smap = parse_map(doc["signal_map"], entry / "meta.json")
        smap = TopicMap(smap.sources, tuple(doc["guessed"]), tuple(doc["missing"]))
        issues = [LogIssue(**i) for i in doc["issues"]]
        return MissionLog(meta, tables, issues, doc["config_json"], smap)
    except Exception:  # noqa: BLE001 - a damaged entry is never trusted, whatever is wrong with it
        shutil.rmtree(entry, ignore_errors=True)
        return None


def store(key: str, log: MissionLog) -> None:
    """Write ``log`` under ``key`` (atomically; errors only lose the cache, never the result)."""
    root = cache_dir()
    try:
        root.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{key}.", dir=root))
        for name, df in log.tables.items():
            table = pa.Table.from_pandas(df, preserve_index=False)
            pq.write_table(table, tmp / f"{name}.parquet", compression="lz4")  # fastest to read back
        meta = dataclasses.asdict(log.meta)
        doc = {
            "key": key,
            "version": CACHE_VERSION,
            "meta": meta,
            "issues": [dataclasses.asdict(i) for i in log.issues],
            "config_json": log.config_json,
            "signal_map": log.signal_map.to_toml(),
            "guessed": list(log.signal_map.guessed),
            "missing": list(log.signal_map.missing),
        }
        (tmp / "meta.json").write_text(json.dumps(doc), encoding="utf-8")
        try:
            os.replace(tmp, root / key)
        except OSError:  # another process stored it first
            shutil.rmtree(tmp, ignore_errors=True)
    except OSError:
        return
