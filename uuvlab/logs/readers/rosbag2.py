"""rosbag2 bags: a folder (metadata.yaml + storage files) or a bare .db3 / .db3.zstd file.

The storage is read directly (the sqlite3 ``topics``/``messages`` tables,
or MCAP channels), not through metadata.yaml's topic list: a bag whose
metadata disagrees with its storage (QoS, types) still yields every stored
message, and the metadata's counts are only used to check what was read.

sqlite3 files are opened ``mode=ro&immutable=1``, so no ``-shm``/``-wal``
file ever appears next to an input; a database with a non-empty ``-wal``
(not checkpointed) is copied with it to a temporary folder and read there.
Compressed files (``.db3.zstd``, ``.mcap.zstd``) are decompressed to a
temporary folder; per-message zstd compression is undone message by message.
"""

from __future__ import annotations

import shutil
import sqlite3
import tempfile
import urllib.parse
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import zstandard
from ruamel.yaml import YAML
from ruamel.yaml.error import YAMLError

from ..detect import MCAP, SQLITE, ZSTD, kind_of_bytes, read_magic, storage_files
from ..errors import LogCorruptError, LogFormatError
from ..issues import LogIssue
from .base import Connection, RawLog, RawMessageTuple, salvage
from .mcap import open_mcap

ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"
SERIALIZATIONS = ("cdr", "ros1")


# metadata.yaml as parsed: YAML of a layout that varies by rosbag2 version, read with .get() and checks
def _load_metadata(path: Path) -> dict[str, Any]:
    try:
        doc = YAML(typ="safe", pure=True).load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, YAMLError) as err:
        raise LogFormatError(path, f"metadata.yaml unreadable: {err}") from err
    info = doc.get("rosbag2_bagfile_information") if isinstance(doc, dict) else None
    if not isinstance(info, dict):
        raise LogFormatError(path, "metadata.yaml has no rosbag2_bagfile_information section")
    return info


def _decompress_file(src: Path, tmp: Path) -> Path:
    """Decompress one zstd storage file into ``tmp``."""
    out = tmp / src.name[: -len(".zstd")] if src.name.endswith(".zstd") else tmp / (src.name + ".raw")
    try:
        with src.open("rb") as fi, out.open("wb") as fo:
            zstandard.ZstdDecompressor().copy_stream(fi, fo)
    except (OSError, zstandard.ZstdError) as err:
        raise LogCorruptError(src, f"zstd-compressed storage file cannot be decompressed: {err}") from err
    return out


def _sqlite_connect(db: Path, tmp_holder: list[Path]) -> sqlite3.Connection:
    """Open a .db3 read-only without touching the folder it is in."""
    wal = db.with_name(db.name + "-wal")
    if wal.is_file() and wal.stat().st_size > 0:
        # immutable=1 would ignore the un-checkpointed pages: read a copy instead
        tmp = Path(tempfile.mkdtemp(prefix="uuvlab-db3-"))
        tmp_holder.append(tmp)
        shutil.copy2(db, tmp / db.name)
        shutil.copy2(wal, tmp / wal.name)
        return sqlite3.connect(str(tmp / db.name))
    uri = "file:" + urllib.parse.quote(str(db.resolve())) + "?mode=ro&immutable=1"
    return sqlite3.connect(uri, uri=True)


class _Sqlite:
    """One sqlite3 storage file: its topics and a message iterator."""

    def __init__(self, db: Path, shown: Path, tmp_holder: list[Path]) -> None:
        self.shown = shown
        try:
            self.con = _sqlite_connect(db, tmp_holder)
            tables = {r[0] for r in self.con.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        except sqlite3.Error as err:
            raise LogCorruptError(shown, f"sqlite3 storage unreadable: {err}") from err
        if not {"topics", "messages"} <= tables:
            raise LogFormatError(shown, "sqlite3 file is not rosbag2 storage (no topics/messages tables)")
        try:
            self.topics = list(self.con.execute("SELECT id, name, type, serialization_format FROM topics ORDER BY id"))
            self.defs: dict[str, tuple[str, str]] = {}
            if "message_definitions" in tables:
                for typ, enc, text in self.con.execute(
                    "SELECT topic_type, encoding, encoded_message_definition FROM message_definitions"
                ):
                    fmt = {"ros2msg": "msg", "ros2idl": "idl"}.get(enc, "")
                    if fmt and text:
                        self.defs[typ] = (text, fmt)
        except sqlite3.Error as err:
            raise LogCorruptError(shown, f"sqlite3 storage unreadable: {err}") from err

    def messages(self, idmap: dict[int, int]) -> sqlite3.Cursor:
        """A cursor over (connection id, timestamp, data), in rowid (= insertion = file) order.

        The topic id -> connection id mapping is done by sqlite, so rows come
        out ready to use (no per-row Python work in the common case).
        """
        known = ",".join(str(int(t)) for t in idmap) or "NULL"
        if all(t == c for t, c in idmap.items()):
            col = "topic_id"
        else:
            col = "CASE topic_id " + " ".join(f"WHEN {int(t)} THEN {int(c)}" for t, c in idmap.items()) + " END"
        return self.con.execute(f"SELECT {col}, timestamp, data FROM messages WHERE topic_id IN ({known}) ORDER BY id")

    def count(self) -> int:
        """All rows of the messages table (sqlite counts them on the small timestamp index)."""
        return int(self.con.execute("SELECT COUNT(*) FROM messages").fetchone()[0])

    def compressed(self) -> bool:
        """Whether the messages carry rosbag2 per-message zstd compression (judged on the first one)."""
        row = self.con.execute("SELECT data FROM messages ORDER BY id LIMIT 1").fetchone()
        return bool(row) and bytes(row[0][:4]) == ZSTD_MAGIC


def open_rosbag2(path: Path) -> RawLog:
    """Open a rosbag2 folder or a bare storage file (.db3, .db3.zstd, .mcap.zstd)."""
    issues: list[LogIssue] = []
    tmp_holder: list[Path] = []
    files, meta = _bag_files(path, issues)
    if meta is not None:
        _check_metadata(path, meta)
    sources = _sources(files, tmp_holder)
    storage = {k for _, _, k in sources}
    fmt = "ros2-sqlite3" if storage == {SQLITE} else "ros2-mcap" if storage == {MCAP} else "ros2-mixed"
    raw = RawLog(path=path, format=fmt, connections={}, iterate=lambda: iter(()), issues=issues)
    raw.closers.append(lambda: _remove_all(tmp_holder))
    if meta is not None:
        raw.promised.update(_promised(meta))
    conns = _Connections(raw, _serializations(meta) if meta is not None else {})
    opened = [_open_storage(shown, real, kind, fmt, raw, conns, tmp_holder) for shown, real, kind in sources]
    raw.iterate = lambda: _Messages(raw, conns).read_all(opened)
    return raw


def _remove_all(folders: list[Path]) -> None:
    for t in folders:
        shutil.rmtree(t, ignore_errors=True)


def _bag_files(path: Path, issues: list[LogIssue]) -> tuple[list[Path], dict[str, Any] | None]:
    """The storage files of a bag (split order) and its metadata (None: a bare file or no metadata.yaml)."""
    if not path.is_dir():
        return [path], None
    mfile = path / "metadata.yaml"
    if not mfile.is_file():
        files = storage_files(path)
        issues.append(
            LogIssue(
                "no-metadata",
                "no metadata.yaml: storage files read directly "
                f"({', '.join(f.name for f in files)}); message counts not checked",
            )
        )
        return files, None
    meta = _load_metadata(mfile)
    files = [path / str(r) for r in meta.get("relative_file_paths") or []]
    missing = [f for f in files if not f.is_file()]
    if missing or not files:
        found = storage_files(path)
        if not found:
            what = ", ".join(str(m.name) for m in missing) or "no relative_file_paths"
            raise LogFormatError(path, f"storage files named in metadata.yaml are missing ({what})")
        issues.append(
            LogIssue(
                "metadata",
                "storage files named in metadata.yaml are missing "
                f"({', '.join(m.name for m in missing)}): read {', '.join(f.name for f in found)} instead",
            )
        )
        files = found
    return files, meta


def _sources(files: list[Path], tmp_holder: list[Path]) -> list[tuple[Path, Path, str | None]]:
    """(shown path, readable path, storage kind) per file; zstd files decompressed to a temporary folder."""
    sources: list[tuple[Path, Path, str | None]] = []
    for f in files:
        kind = kind_of_bytes(read_magic(f))
        if kind == ZSTD:
            if not tmp_holder:
                tmp_holder.append(Path(tempfile.mkdtemp(prefix="uuvlab-zstd-")))
            plain = _decompress_file(f, tmp_holder[0])
            sources.append((f, plain, kind_of_bytes(read_magic(plain))))
        else:
            sources.append((f, f, kind))
    for shown, _, kind in sources:
        if kind not in (SQLITE, MCAP):
            raise LogFormatError(shown, "is neither sqlite3 nor MCAP rosbag2 storage")
    return sources


def _topic_entries(meta: dict[str, Any]) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """(topic_metadata, the entry) of each topics_with_message_count entry of metadata.yaml."""
    return [(e.get("topic_metadata") or {}, e) for e in meta.get("topics_with_message_count") or []]


def _promised(meta: dict[str, Any]) -> dict[str, int]:
    """Messages per topic the metadata promises."""
    promised: dict[str, int] = {}
    for tm, entry in _topic_entries(meta):
        if tm.get("name") is not None:
            name = str(tm["name"])
            promised[name] = promised.get(name, 0) + int(entry.get("message_count") or 0)
    return promised


def _serializations(meta: dict[str, Any]) -> dict[str, str]:
    """Each topic's serialization_format as the metadata states it."""
    return {str(tm.get("name")): str(tm.get("serialization_format", "")) for tm, _ in _topic_entries(meta)}


class _Connections:
    """The bag's connections: one id per (topic, type), unique across the split files."""

    def __init__(self, raw: RawLog, serializations: dict[str, str]) -> None:
        self._raw = raw
        self._ser = serializations
        self._ids: dict[tuple[str, str], int] = {}

    def id_of(self, topic: str, msgtype: str, text: str, fmt: str, serialization: str) -> int:
        """The connection id of (topic, type), registered with its definition on first sight."""
        key = (topic, msgtype)
        if key not in self._ids:
            cid = len(self._ids) + 1
            self._ids[key] = cid
            # metadata.yaml's serialization_format wins when the storage leaves it empty
            ser = serialization or self._ser.get(topic, "cdr")
            self._raw.connections[cid] = Connection(cid, topic, msgtype, text, fmt, ser)
        return self._ids[key]

    def of(self, c: Connection) -> int:
        """The bag-wide id of a storage file's connection."""
        return self.id_of(c.topic, c.msgtype, c.msgdef, c.msgdef_format, c.serialization)


#: An opened storage file (sqlite3 or mcap), the file's topic/channel id -> connection id, its shown path.
_Storage = tuple[_Sqlite | RawLog, dict[int, int], Path]


def _open_storage(
    shown: Path, real: Path, kind: str | None, fmt: str, raw: RawLog, conns: _Connections, tmp_holder: list[Path]
) -> _Storage:
    """Open one storage file and register its topics."""
    if kind != SQLITE:
        sub = open_mcap(real, fmt, source=shown)
        raw.closers.append(sub.close)
        return (sub, {ccid: conns.of(c) for ccid, c in sub.connections.items()}, shown)
    journal = shown.with_name(shown.name + "-journal")
    if journal.is_file() and journal.stat().st_size > 0:
        raw.issues.append(
            LogIssue(
                "uncommitted",
                f"{journal.name} exists: the recorder stopped inside a "
                "transaction, its uncommitted messages are lost (not in the database)",
            )
        )
    db = _Sqlite(real, shown, tmp_holder)
    raw.closers.append(db.con.close)
    idmap: dict[int, int] = {}
    for tid, name, typ, serialization in db.topics:
        text, dfmt = db.defs.get(typ, ("", ""))
        idmap[tid] = conns.id_of(name, typ, text, dfmt, serialization)
    return (db, idmap, shown)


class _Messages:
    """One pass over the storage files in split order; ``read`` counts across them for salvage findings."""

    def __init__(self, raw: RawLog, conns: _Connections) -> None:
        self._raw = raw
        self._conns = conns
        self._dctx = zstandard.ZstdDecompressor()
        self.read = 0

    def read_all(self, opened: list[_Storage]) -> Iterator[RawMessageTuple]:
        """Every message of every storage file, in file order."""
        for src, idmap, shown in opened:
            if isinstance(src, _Sqlite):
                yield from self._sqlite(src, idmap, shown)
            else:
                yield from self._mcap(src, idmap, shown)
                self._raw.issues.extend(src.issues)

    def _sqlite(self, db: _Sqlite, idmap: dict[int, int], shown: Path) -> Iterator[RawMessageTuple]:
        before = self.read
        try:
            cursor = db.messages(idmap)
            if db.compressed():  # rosbag2 per-message compression
                dctx = self._dctx
                for cid, t, data in cursor:
                    if data[:4] == ZSTD_MAGIC:
                        data = dctx.decompress(data)
                    self.read += 1
                    yield cid, t, data
            else:
                # batches: the rows go out without a Python step each
                while batch := cursor.fetchmany(4096):
                    yield from batch
                    self.read += len(batch)
            # rows the SELECT skipped: topic ids the topics table does not know
            unknown = db.count() - (self.read - before)
            if unknown > 0:
                self._raw.issues.append(
                    LogIssue(
                        "unknown-topic-id",
                        f"{shown.name} holds {unknown} messages whose "
                        "topic id is not in its topics table: they cannot be read",
                    )
                )
        except (sqlite3.Error, zstandard.ZstdError) as err:
            salvage(shown, self._raw.issues, self.read, err, "in its messages table")

    def _mcap(self, sub: RawLog, remap: dict[int, int], shown: Path) -> Iterator[RawMessageTuple]:
        dctx = self._dctx
        read = self.read  # a local in the loop: this is the per-message path of mcap storage
        try:
            for ccid, t, data in sub.iterate():
                cid = remap.get(ccid)
                if cid is None:
                    cid = remap[ccid] = self._conns.of(sub.connections[ccid])
                if data[:4] == ZSTD_MAGIC:
                    try:
                        data = dctx.decompress(data)
                    except zstandard.ZstdError as err:
                        salvage(shown, self._raw.issues, read, err, "in a compressed message")
                        break
                read += 1
                yield cid, t, data
        finally:
            self.read = read


def _check_metadata(path: Path, meta: dict[str, Any]) -> None:
    """Refuse bags whose metadata says no topic is serialized in a format uuvlab reads."""
    entries = [e.get("topic_metadata") or {} for e in meta.get("topics_with_message_count") or []]
    bad = [
        (str(tm.get("name")), str(tm.get("serialization_format", "")))
        for tm in entries
        if str(tm.get("serialization_format", "cdr")) not in SERIALIZATIONS
    ]
    if entries and len(bad) == len(entries):
        topic, ser = bad[0]
        raise LogFormatError(
            path, f"topics are serialized as {ser!r} (e.g. {topic}); uuvlab reads {' and '.join(SERIALIZATIONS)} only"
        )
