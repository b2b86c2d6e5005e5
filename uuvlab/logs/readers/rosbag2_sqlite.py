"""The sqlite3 storage of a rosbag2 bag, read as possibly damaged.

sqlite3 files are opened ``mode=ro&immutable=1``, so no ``-shm``/``-wal``
file ever appears next to an input; a database with a non-empty ``-wal``
(not checkpointed) is copied with it to a temporary folder and read there.

SQLite's column types are advisory: any cell may hold NULL, an integer,
text or a blob whatever the schema says. Every value read is checked: the
topics rows with ``typeof()`` in the query (a row whose id, name or type
has the wrong type is not used); the messages rows as they come out, a
batch at a time (``Sqlite.columns``: a C-level type check of each column,
about a third of what the same ``typeof()`` filter costs sqlite), a row
whose topic id is unknown, whose timestamp is not an integer or whose data
is not a blob left out and counted (``Sqlite.damaged``). A damaged byte in a text is U+FFFD, and
sqlite errors (including a damaged schema, whose text Python may fail to
decode) are ``SQLITE_DAMAGE``. A file sqlite refuses as a whole (truncated,
damaged schema) is read as far as its intact pages go (``Sqlite.damage``).

The messages of an intact file opened in place are scanned through apsw
(``Sqlite.fast_batches``), rosbags' own sqlite binding, which hands out a
row in about 60 % of the time Python's ``sqlite3`` takes. The first error
it raises (damage, a text it cannot decode) hands the scan back to
``sqlite3`` at the start of the batch it was in, so what is read, salvaged
and reported is what the ``sqlite3`` scan alone gives.
"""

from __future__ import annotations

import shutil
import sqlite3
import tempfile
import urllib.parse
from collections.abc import Iterator
from itertools import islice
from operator import itemgetter
from pathlib import Path
from typing import Any

from ..errors import LogCorruptError, LogFormatError

try:
    import apsw

    #: what the apsw scan may raise: it then hands over to sqlite3
    FAST_ERRORS: tuple[type[BaseException], ...] = (apsw.Error, UnicodeDecodeError)
except ImportError:  # rosbags installs it; without it the sqlite3 scan reads everything
    apsw = None  # type: ignore[assignment]
    FAST_ERRORS = ()

ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"


def _sqlite_connect(db: Path, tmp_holder: list[Path]) -> tuple[sqlite3.Connection, str | None]:
    """Open a .db3 read-only without touching the folder it is in; its immutable URI (None: a copy)."""
    wal = db.with_name(db.name + "-wal")
    if wal.is_file() and wal.stat().st_size > 0:
        # immutable=1 would ignore the un-checkpointed pages: read a copy instead
        tmp = Path(tempfile.mkdtemp(prefix="uuvlab-db3-"))
        tmp_holder.append(tmp)
        shutil.copy2(db, tmp / db.name)
        shutil.copy2(wal, tmp / wal.name)
        return sqlite3.connect(str(tmp / db.name)), None
    uri = "file:" + urllib.parse.quote(str(db.resolve())) + "?mode=ro&immutable=1"
    return sqlite3.connect(uri, uri=True), uri


#: The topics table, with whether the row's values have the types rosbag2 writes (sqlite's are advisory).
_TOPICS = (
    "SELECT id, name, type, serialization_format, typeof(id) = 'integer' AND typeof(name) = 'text' "
    "AND typeof(type) = 'text' AND typeof(serialization_format) IN ('text', 'null') FROM topics ORDER BY id"
)
#: A messages row is read only when its timestamp is an integer and its data a blob; others are damage.
_ROW_OK = "typeof(timestamp) = 'integer' AND typeof(data) = 'blob'"
_MESSAGES = "SELECT topic_id, timestamp, data FROM messages ORDER BY id"
#: a scan in file order reads each page once: sqlite's default 2 MB page cache is only peak RSS
_SMALL_CACHE = "PRAGMA cache_size = -256"
SQLITE_DAMAGE = (sqlite3.Error, UnicodeDecodeError)
#: (topic or connection id, timestamp, data) of one messages row
Row = tuple[int, int, bytes]
#: A batch of messages as columns: connection ids, log times, payloads (file order, equal lengths).
Columns = tuple[list[int], list[int], list[bytes]]
_FIRST, _SECOND, _THIRD = itemgetter(0), itemgetter(1), itemgetter(2)


def columns_of(rows: list[Row]) -> Columns:
    """Rows as three columns (C-level, no Python step per row)."""
    return list(map(_FIRST, rows)), list(map(_SECOND, rows)), list(map(_THIRD, rows))


def _text(b: bytes) -> str:
    """sqlite TEXT as str; a damaged byte becomes U+FFFD instead of an exception."""
    return b.decode("utf-8", "replace")


def _sqlite_why(err: BaseException) -> str:
    # sqlite's message quotes the damaged schema text, which Python may fail to decode
    if isinstance(err, UnicodeDecodeError) and isinstance(err.object, bytes):
        return err.object.decode("utf-8", "replace")
    return str(err)


class Sqlite:
    """One sqlite3 storage file: its topics and a message iterator."""

    def __init__(self, db: Path, shown: Path, tmp_holder: list[Path]) -> None:
        self.shown = shown
        #: rows of the topics table that cannot be used, as (id, name) shown to the user
        self.bad_topics: list[str] = []
        #: why sqlite refused the file before it was read past its damage ("" when it did not)
        self.damage = ""
        try:
            self.con, self.uri = _sqlite_connect(db, tmp_holder)
            self.con.text_factory = _text
            tables = self._tables()
            self.con.execute(_SMALL_CACHE)  # after _tables: the pragma reads the schema, which may be damaged
            if not {"topics", "messages"} <= tables:
                raise LogFormatError(shown, "sqlite3 file is not rosbag2 storage (no topics/messages tables)")
            self.topics: list[tuple[int, str, str, str]] = []
            for tid, name, typ, ser, ok in self.con.execute(_TOPICS):
                if ok:
                    self.topics.append((tid, name, typ, ser or ""))
                else:
                    self.bad_topics.append(f"{tid!r} ({name!r}, {typ!r})")
            self.defs = self._definitions() if "message_definitions" in tables else {}
        except SQLITE_DAMAGE as err:
            raise LogCorruptError(shown, f"sqlite3 storage unreadable: {_sqlite_why(err)}") from err

    def _tables(self) -> set[str]:
        """The table names; a file sqlite refuses as a whole is opened again to read its intact pages.

        sqlite refuses a truncated file (fewer pages than its header says) or a
        damaged schema text outright; with ``writable_schema`` (harmless on a
        read-only connection) it reads what the intact pages hold, and a read
        that reaches the damage fails there (the messages before it are kept).
        """
        query = "SELECT name FROM sqlite_master WHERE type='table'"
        try:
            return {r[0] for r in self.con.execute(query)}
        except SQLITE_DAMAGE as err:
            self.damage = _sqlite_why(err)
        self.con.execute("PRAGMA writable_schema = ON")
        return {r[0] for r in self.con.execute(query)}

    def _definitions(self) -> dict[str, tuple[str, str]]:
        defs: dict[str, tuple[str, str]] = {}
        for typ, enc, text in self.con.execute(
            "SELECT topic_type, encoding, encoded_message_definition FROM message_definitions"
        ):
            fmt = {"ros2msg": "msg", "ros2idl": "idl"}.get(enc, "") if isinstance(enc, str) else ""
            if fmt and isinstance(typ, str) and isinstance(text, str) and text:
                defs[typ] = (text, fmt)
        return defs

    def messages(self, skip: int = 0) -> sqlite3.Cursor:
        """A cursor over every row (topic id, timestamp, data) but the first ``skip``, in rowid
        (= insertion = file) order. What can be read of them is sorted out by ``columns`` / ``readable``.
        """
        return self.con.execute(_MESSAGES + " LIMIT -1 OFFSET ?", (skip,))

    def batches(self, idmap: dict[int, int], size: int) -> Iterator[Columns]:
        """The readable rows (``columns``), ``size`` rows a batch: through apsw as far as it goes (the
        fast scan), then sqlite3 from the start of the batch its error cut short, which decides what it is."""
        scanned = 0
        fast = self.fast_batches(size)
        if fast is not None:
            try:
                for batch in fast:
                    cols = self.columns(batch, idmap)
                    scanned += len(batch)
                    yield cols
                return
            except FAST_ERRORS:
                pass
        cursor = self.messages(scanned)
        while batch := cursor.fetchmany(size):
            yield self.columns(batch, idmap)

    def fast_batches(self, size: int) -> Iterator[list[Any]] | None:
        """The rows of ``messages`` through apsw, ``size`` at a time (a batch an error cut short is not
        handed out); None when apsw is missing, or the file is a copy or was refused as damaged."""
        if apsw is None or self.uri is None or self.damage:
            return None
        try:
            con = apsw.Connection(self.uri, flags=apsw.SQLITE_OPEN_READONLY | apsw.SQLITE_OPEN_URI)
            con.execute(_SMALL_CACHE)
            cursor = con.execute(_MESSAGES)
        except FAST_ERRORS:
            return None
        return _apsw_batches(con, cursor, size)

    @staticmethod
    def readable(row: tuple[object, object, object], idmap: dict[int, int]) -> Row | None:
        """One row as (connection id, timestamp, data); None when the SQL filter ``_ROW_OK`` and
        ``topic_id IN (idmap)`` would leave it out (sqlite's types map to Python's one to one)."""
        tid, t, data = row
        cid = idmap.get(tid)  # type: ignore[call-overload]  # any sqlite value: int, float, str, bytes, None
        if cid is None or type(t) is not int or type(data) is not bytes:
            return None
        return cid, t, data

    @staticmethod
    def columns(rows: list[Row], idmap: dict[int, int]) -> Columns:
        """The readable rows of a batch as columns (connection ids, timestamps, data): ``readable`` of
        every row, checked a column at a time when the whole batch is sound (the common case)."""
        tids, times, data = columns_of(rows)
        seen = set(tids)
        if set(map(type, times)) <= {int} and set(map(type, data)) <= {bytes} and seen <= idmap.keys():
            if all(type(t) is int and idmap[t] == t for t in seen):
                return tids, times, data
            return list(map(idmap.__getitem__, tids)), times, data
        kept = [r for r in (Sqlite.readable(row, idmap) for row in rows) if r is not None]
        return columns_of(kept)

    def count(self) -> int:
        """All rows of the messages table (sqlite counts them on the small timestamp index)."""
        return int(self.con.execute("SELECT COUNT(*) FROM messages").fetchone()[0])

    def damaged(self, idmap: dict[int, int]) -> int:
        """Rows of known topics that ``messages`` left out for a timestamp or data of the wrong type."""
        known = ",".join(str(int(t)) for t in idmap) or "NULL"
        q = f"SELECT COUNT(*) FROM messages WHERE topic_id IN ({known}) AND NOT ({_ROW_OK})"
        return int(self.con.execute(q).fetchone()[0])

    def compressed(self) -> bool:
        """Whether the messages carry rosbag2 per-message zstd compression (judged on the first one)."""
        row = self.con.execute(f"SELECT data FROM messages WHERE {_ROW_OK} ORDER BY id LIMIT 1").fetchone()
        return bool(row) and bytes(row[0][:4]) == ZSTD_MAGIC


def _apsw_batches(con: Any, cursor: Any, size: int) -> Iterator[list[Any]]:
    try:
        while batch := list(islice(cursor, size)):
            yield batch
    finally:
        con.close()
