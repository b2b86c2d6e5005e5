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
import tempfile
from collections.abc import Iterator
from pathlib import Path

import zstandard

from ..detect import MCAP, SQLITE, ZSTD, kind_of_bytes, read_magic, storage_files
from ..errors import LogCorruptError, LogFormatError
from ..issues import LogIssue
from .base import Connection, RawLog, RawMessageTuple, salvage
from .mcap import open_mcap
from .metadata import BagMetadata, check_folder
from .rosbag2_sqlite import SQLITE_DAMAGE, ZSTD_MAGIC, Columns, Sqlite, columns_of

SERIALIZATIONS = ("cdr", "ros1")


#: A whole-file zstd storage file may inflate this many times its size at most (a bomb is refused),
#: and never into the last MAX_DISK_MARGIN bytes of the temporary folder's disk.
MAX_FILE_RATIO = 200
MAX_DISK_MARGIN = 256 << 20
_PIECE = 4 << 20


def _decompress_file(src: Path, tmp: Path) -> Path:
    """Decompress one zstd storage file into ``tmp``, streaming, bounded by ratio and free disk."""
    out = tmp / src.name[: -len(".zstd")] if src.name.endswith(".zstd") else tmp / (src.name + ".raw")
    try:
        limit = min(max(64 << 20, MAX_FILE_RATIO * src.stat().st_size), shutil.disk_usage(tmp).free - MAX_DISK_MARGIN)
        written = 0
        with src.open("rb") as fi, out.open("wb") as fo:
            reader = zstandard.ZstdDecompressor().stream_reader(fi)
            while piece := reader.read(_PIECE):
                written += len(piece)
                if written > limit:
                    raise LogCorruptError(
                        src, f"zstd-compressed storage file inflates beyond {limit >> 20} MiB: refused (bomb?)"
                    )
                fo.write(piece)
    except (OSError, zstandard.ZstdError) as err:
        raise LogCorruptError(src, f"zstd-compressed storage file cannot be decompressed: {err}") from err
    return out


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
    raw.iterate = (_SqliteIterate if storage == {SQLITE} else _Iterate)(raw, conns, opened)
    return raw


def _remove_all(folders: list[Path]) -> None:
    for t in folders:
        shutil.rmtree(t, ignore_errors=True)


def _bag_files(path: Path, issues: list[LogIssue]) -> tuple[list[Path], BagMetadata | None]:
    """The storage files of a bag (split order) and its metadata (None: a bare file or no metadata.yaml).

    metadata.yaml and every file it names must be inside the bag's folder (``check_folder``).
    """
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
    meta, files = check_folder(path)
    missing = [f for f in files if not _is_file(f)]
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


def _is_file(p: Path) -> bool:
    try:
        return p.is_file()
    except (OSError, ValueError):  # a name too long for the file system, say
        return False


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
    for shown, _, storage in sources:
        if storage not in (SQLITE, MCAP):
            raise LogFormatError(shown, "is neither sqlite3 nor MCAP rosbag2 storage")
    return sources


def _promised(meta: BagMetadata) -> dict[str, int]:
    """Messages per topic the metadata promises."""
    promised: dict[str, int] = {}
    for e in meta.topics:
        if e.name is not None:
            promised[e.name] = promised.get(e.name, 0) + e.message_count
    return promised


def _serializations(meta: BagMetadata) -> dict[str, str]:
    """Each topic's serialization_format as the metadata states it."""
    return {e.name: e.serialization_format or "" for e in meta.topics if e.name is not None}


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
_Storage = tuple[Sqlite | RawLog, dict[int, int], Path]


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
    db = Sqlite(real, shown, tmp_holder)
    raw.closers.append(db.con.close)
    if db.damage:
        raw.issues.append(
            LogIssue(
                "salvaged",
                f"{shown.name}: sqlite refused the file as damaged ({db.damage}): read what its intact pages hold",
            )
        )
    if db.bad_topics:
        raw.issues.append(
            LogIssue(
                "damaged-topic",
                f"{shown.name}: topics row(s) {', '.join(db.bad_topics[:5])} hold values of the wrong type "
                "(NULL name or type, text id, ...): their messages cannot be read",
            )
        )
    idmap: dict[int, int] = {}
    for tid, name, typ, serialization in db.topics:
        text, dfmt = db.defs.get(typ, ("", ""))
        idmap[tid] = conns.id_of(name, typ, text, dfmt, serialization)
    return (db, idmap, shown)


class _Iterate:
    """``RawLog.iterate`` of a bag: its messages one by one."""

    def __init__(self, raw: RawLog, conns: _Connections, opened: list[_Storage]) -> None:
        self._raw, self._conns, self._opened = raw, conns, opened

    def __call__(self) -> Iterator[RawMessageTuple]:
        return _Messages(self._raw, self._conns).messages(self._opened)


class _SqliteIterate(_Iterate):
    """``RawLog.iterate`` of a sqlite3 bag, which also hands out its messages as columns: what sqlite
    gives at once, so ``intake``'s batched path makes no Python step per message (mcap storage stays
    on the per-message loop, which its own walk feeds as fast, in less memory)."""

    def batches(self) -> Iterator[Columns]:
        """Every message of every storage file, in file order, in batches of at most ``BATCH``."""
        return _Messages(self._raw, self._conns).batches(self._opened)


#: Rows per batch: what one ``fetchmany`` returns (a sqlite error inside one loses that batch's rows).
BATCH = 4096


class _Messages:
    """One pass over the storage files in split order; ``read`` counts across them for salvage findings."""

    def __init__(self, raw: RawLog, conns: _Connections) -> None:
        self._raw = raw
        self._conns = conns
        self._dctx = zstandard.ZstdDecompressor()
        self.read = 0

    def messages(self, opened: list[_Storage]) -> Iterator[RawMessageTuple]:
        """Every message of every storage file, in file order."""
        for src, idmap, shown in opened:
            if isinstance(src, Sqlite):
                for cids, times, data in self._sqlite(src, idmap, shown):
                    yield from zip(cids, times, data)
            else:
                yield from self._mcap(src, idmap, shown)
                self._raw.issues.extend(src.issues)

    def batches(self, opened: list[_Storage]) -> Iterator[Columns]:
        """Every message of sqlite3 storage files, in file order, as batches of columns."""
        for src, idmap, shown in opened:
            assert isinstance(src, Sqlite), "batches are for sqlite3 storage only"
            yield from self._sqlite(src, idmap, shown)

    def _sqlite(self, db: Sqlite, idmap: dict[int, int], shown: Path) -> Iterator[Columns]:
        before = self.read
        rows: list[RawMessageTuple] = []  # the compressed path's batch being filled
        try:
            if db.compressed():  # rosbag2 per-message compression: row by row, as far as the damage
                dctx = self._dctx
                for row in db.messages():
                    if (msg := db.readable(row, idmap)) is None:
                        continue
                    cid, t, data = msg
                    if data[:4] == ZSTD_MAGIC:
                        data = _unzstd(dctx, data)
                    rows.append((cid, t, data))
                    self.read += 1
                    if len(rows) == BATCH:
                        yield columns_of(rows)
                        rows = []
                if rows:
                    yield columns_of(rows)
                    rows = []
            else:
                for cols in db.batches(idmap, BATCH):
                    self.read += len(cols[0])
                    yield cols
            skipped = db.count() - (self.read - before)
            if skipped > 0:
                self._skipped(db, idmap, shown, skipped)
        except (*SQLITE_DAMAGE, zstandard.ZstdError) as err:
            if rows:  # the messages before the damage are kept
                yield columns_of(rows)
            salvage(shown, self._raw.issues, self.read, err, "in its messages table")

    def _skipped(self, db: Sqlite, idmap: dict[int, int], shown: Path, skipped: int) -> None:
        """Say why rows the SELECT left out were not read: an unknown topic id, or values of the wrong type."""
        damaged = db.damaged(idmap)
        if damaged:
            what = f"{shown.name} holds {damaged} messages whose timestamp or data is not stored as an integer / a blob"
            if self.read == 0:
                raise LogCorruptError(shown, f"damaged messages table, no message could be read ({what})")
            self._raw.issues.append(LogIssue("damaged-rows", f"{what} (NULL, text, ...): skipped as damage"))
        if skipped - damaged > 0 and db.damage:
            self._raw.issues.append(
                LogIssue("salvaged", f"{shown.name}: {skipped - damaged} stored messages are in its damaged pages")
            )
        elif skipped - damaged > 0:
            self._raw.issues.append(
                LogIssue(
                    "unknown-topic-id",
                    f"{shown.name} holds {skipped - damaged} messages whose "
                    "topic id is not in its topics table (or is damaged there): they cannot be read",
                )
            )

    def _mcap(self, sub: RawLog, remap: dict[int, int], shown: Path) -> Iterator[RawMessageTuple]:
        dctx = self._dctx
        read = self.read  # a local in the loop: this is the per-message path of mcap storage
        stray: dict[int, int] = {}  # channel id no Channel record defines -> messages
        try:
            for ccid, t, data in sub.iterate():
                cid = remap.get(ccid)
                if cid is None:
                    conn = sub.connections.get(ccid)
                    if conn is None:
                        stray[ccid] = stray.get(ccid, 0) + 1
                        continue
                    cid = remap[ccid] = self._conns.of(conn)
                if data[:4] == ZSTD_MAGIC:
                    try:
                        data = _unzstd(dctx, data)
                    except zstandard.ZstdError as err:
                        salvage(shown, self._raw.issues, read, err, "in a compressed message")
                        break
                read += 1
                yield cid, t, data
        finally:
            self.read = read
            if stray:
                ids = ", ".join(str(i) for i in sorted(stray)[:5]) + (", ..." if len(stray) > 5 else "")
                self._raw.issues.append(
                    LogIssue(
                        "unknown-connection",
                        f"{sum(stray.values())} message(s) of channel id(s) {ids}, which {shown.name} does not "
                        "define, were not read (damaged ids?)",
                    )
                )


#: The most one message may declare uncompressed (a zstd frame header states it; decompress allocates it).
MESSAGE_CAP = 1 << 30


def _unzstd(dctx: zstandard.ZstdDecompressor, data: bytes) -> bytes:
    """One per-message zstd frame decompressed; a frame declaring more than ``MESSAGE_CAP`` is damage."""
    if zstandard.frame_content_size(data) > MESSAGE_CAP:
        raise zstandard.ZstdError(f"a message declares more than {MESSAGE_CAP >> 30} GiB uncompressed")
    return dctx.decompress(data)


def _check_metadata(path: Path, meta: BagMetadata) -> None:
    """Refuse bags whose metadata says no topic is serialized in a format uuvlab reads."""
    bad = [
        (str(e.name), e.serialization_format)
        for e in meta.topics
        if e.serialization_format is not None and e.serialization_format not in SERIALIZATIONS
    ]
    if meta.topics and len(bad) == len(meta.topics):
        topic, ser = bad[0]
        raise LogFormatError(
            path, f"topics are serialized as {ser!r} (e.g. {topic}); uuvlab reads {' and '.join(SERIALIZATIONS)} only"
        )
