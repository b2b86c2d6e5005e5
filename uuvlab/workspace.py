"""The log library of the dashboard: datasets and uploads, content-addressed by sha256.

Layout of a workspace folder (default ``.uuvlab-workspace/`` in the repo, or
``$UUVLAB_WORKSPACE``)::

    index.json            sha256 -> entry (name shown, stored path, source, size)
    logs/<sha256>/<name>  an uploaded log (a zip is stored extracted: the log inside)
    maps/<sha256>.toml    the topic map saved for that log (optional)
    uuvlab.duckdb         the campaign results database of the dashboard and the CLI (``campaign.store.default_db``)
    tmp/                  uploads being written (renamed into place when complete)

Uploads are keyed by the sha256 of the bytes received, so the same file
uploaded twice is stored once. Datasets are registered by reference (their
path is kept, nothing is copied), so the campaign.toml beside them still
applies when they are scored. A user's file name never becomes a path as
given: it is reduced to a safe base name first, and zip archives are only
extracted through ``uuvlab.logs.safezip``.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, BinaryIO

from uuvlab.atomic import write_json_atomic, write_text_atomic
from uuvlab.errors import UuvlabError
from uuvlab.logs.detect import LOG_SUFFIXES

PathLike = str | Path

DEFAULT_MAX_UPLOAD_BYTES = 1024**3
_SAFE = re.compile(r"[^A-Za-z0-9._-]+")
_SHA = re.compile(r"^[0-9a-f]{64}$")


class WorkspaceError(UuvlabError):
    """An upload or library operation refused: the message names the file and why."""

    def __init__(self, name: str, problem: str) -> None:
        self.name = name
        self.problem = problem
        super().__init__(f"{name}: {problem}")


def repo_root() -> Path:
    """The folder holding the uuvlab package's repository (``datasets/``, ``app/``)."""
    return Path(__file__).resolve().parent.parent


def default_root() -> Path:
    """``$UUVLAB_WORKSPACE``, else ``.uuvlab-workspace/`` in the repository (``campaign.store.workspace_root``:
    the CLI's results database is in the same folder)."""
    from uuvlab.campaign.store import workspace_root

    return workspace_root()


def safe_name(name: str) -> str:
    """A user-given file name reduced to a harmless base name (no folders, no dots first).

    Raises ``WorkspaceError`` when nothing usable is left or the ending is not
    one of ``uuvlab.logs.detect.LOG_SUFFIXES``.
    """
    base = re.split(r"[\\/]", str(name))[-1]
    base = _SAFE.sub("_", base).lstrip(".")[-120:]
    if not base or base in (".", ".."):
        raise WorkspaceError(repr(name), "not a usable file name")
    if not base.lower().endswith(LOG_SUFFIXES):
        raise WorkspaceError(base, f"not a log upload (accepted: {', '.join(LOG_SUFFIXES)})")
    return base


@dataclass(frozen=True)
class LogEntry:
    """One log of the library."""

    sha256: str
    name: str
    path: str
    source: str  # "upload" or "dataset"
    size_bytes: int
    added_ns: int

    @property
    def label(self) -> str:
        """What a person picks it by: name, source and a short digest."""
        return f"{self.name} ({self.source}, {self.sha256[:8]})"


class Workspace:
    """The log library in one folder (see the module docstring)."""

    def __init__(self, root: PathLike | None = None, *, max_upload_bytes: int = DEFAULT_MAX_UPLOAD_BYTES) -> None:
        self.root = Path(root) if root is not None else default_root()
        self.max_upload_bytes = int(max_upload_bytes)
        for sub in ("logs", "maps", "tmp"):
            (self.root / sub).mkdir(parents=True, exist_ok=True)

    # --- paths -------------------------------------------------------------------

    @property
    def db_path(self) -> Path:
        """The campaign results database of this workspace (for the default one, ``campaign.store.default_db()``)."""
        # imported here: the store brings pandas, which reading the library does not need
        from uuvlab.campaign.store import DEFAULT_DB

        return self.root / DEFAULT_DB

    def _index_path(self) -> Path:
        return self.root / "index.json"

    def _read_index(self) -> dict[str, dict[str, Any]]:
        try:
            data = json.loads(self._index_path().read_text(encoding="utf-8"))
        except FileNotFoundError:
            return {}
        except (OSError, ValueError) as err:
            raise WorkspaceError(str(self._index_path()), f"library index unreadable: {err}") from err
        return data if isinstance(data, dict) else {}

    def _write_index(self, index: dict[str, dict[str, Any]]) -> None:
        write_json_atomic(self._index_path(), index)

    # --- reading -------------------------------------------------------------------

    def entries(self) -> list[LogEntry]:
        """Every log of the library whose file still exists, datasets first, then by name."""
        out = []
        for sha, d in self._read_index().items():
            try:
                e = LogEntry(
                    sha256=sha,
                    name=str(d["name"]),
                    path=str(d["path"]),
                    source=str(d["source"]),
                    size_bytes=int(d["size_bytes"]),
                    added_ns=int(d["added_ns"]),
                )
            except (KeyError, TypeError, ValueError):
                continue  # a damaged entry is skipped, not fatal
            if Path(e.path).exists():
                out.append(e)
        return sorted(out, key=lambda e: (e.source != "dataset", e.path))

    def get(self, sha256: str) -> LogEntry:
        """The entry with this digest (``WorkspaceError`` when unknown)."""
        for e in self.entries():
            if e.sha256 == sha256:
                return e
        raise WorkspaceError(sha256[:12], "no such log in the library")

    def find_path(self, path: PathLike) -> LogEntry | None:
        """The entry stored at (or registered for) ``path``, if any."""
        want = str(Path(path).resolve())
        for e in self.entries():
            if str(Path(e.path).resolve()) == want:
                return e
        return None

    # --- adding --------------------------------------------------------------------

    def register(self, path: PathLike, *, source: str = "dataset") -> LogEntry:
        """Add a log by reference (nothing copied); its key is the log layer's sha256 of it."""
        from uuvlab.logs import sha256_of

        p = Path(path).resolve()
        if not p.exists():
            raise WorkspaceError(str(path), "no such file or folder")
        known = self.find_path(p)
        if known is not None:
            return known
        sha = sha256_of(p)
        size = sum(f.stat().st_size for f in p.rglob("*") if f.is_file()) if p.is_dir() else p.stat().st_size
        return self._add(sha, p.name, p, source, size)

    def preload(self, folder: PathLike) -> list[LogEntry]:
        """Register every log under ``folder`` (as ``uuvlab score`` finds them)."""
        from uuvlab.campaign.plan import find_runs

        return [self.register(log) for _, log in find_runs([str(folder)])]

    def add_upload(self, name: str, data: bytes | BinaryIO) -> LogEntry:
        """Store an uploaded log (bytes or a binary stream); the same content twice is one copy.

        A ``.zip`` is checked and extracted by ``uuvlab.logs.safezip`` and the log
        inside is stored. Raises ``WorkspaceError`` (bad name, too large) or the
        log layer's ``UnsafeArchiveError`` / ``LogCorruptError`` for a bad zip.
        """
        base = safe_name(name)
        tmpdir = Path(tempfile.mkdtemp(prefix="up-", dir=self.root / "tmp"))
        try:
            blob = tmpdir / base
            h, size = hashlib.sha256(), 0
            stream = _as_stream(data)
            with blob.open("wb") as fo:
                while chunk := stream.read(1 << 22):
                    size += len(chunk)
                    if size > self.max_upload_bytes:
                        raise WorkspaceError(base, f"larger than the upload limit of {_mb(self.max_upload_bytes)}")
                    h.update(chunk)
                    fo.write(chunk)
            if size == 0:
                raise WorkspaceError(base, "the file is empty")
            sha = h.hexdigest()
            index = self._read_index()
            if sha in index and Path(str(index[sha]["path"])).exists():
                return self.get(sha)
            final_dir = self.root / "logs" / sha
            if base.lower().endswith(".zip"):
                from uuvlab.logs.safezip import extract_zip, log_inside

                inner = log_inside(extract_zip(blob, tmpdir / "x"), blob)
                staged, shown = inner, f"{base} -> {inner.name}"
            else:
                staged, shown = blob, base
            shutil.rmtree(final_dir, ignore_errors=True)
            final_dir.mkdir(parents=True)
            dest = final_dir / staged.name
            os.replace(staged, dest)
            return self._add(sha, shown, dest, "upload", size)
        finally:
            shutil.rmtree(tmpdir, ignore_errors=True)

    def _add(self, sha: str, name: str, path: Path, source: str, size: int) -> LogEntry:
        index = self._read_index()
        entry = LogEntry(sha, name, str(path), source, int(size), time.time_ns())
        index[sha] = {k: v for k, v in asdict(entry).items() if k != "sha256"}
        self._write_index(index)
        return entry

    def remove(self, sha256: str) -> None:
        """Forget a log; an uploaded one is deleted from the workspace (datasets are left alone)."""
        if not _SHA.match(sha256):
            raise WorkspaceError(sha256[:12], "not a sha256 digest")
        index = self._read_index()
        entry = index.pop(sha256, None)
        if entry is None:
            return
        self._write_index(index)
        if entry.get("source") == "upload":
            shutil.rmtree(self.root / "logs" / sha256, ignore_errors=True)
        _unlink(self.root / "maps" / f"{sha256}.toml")

    # --- topic maps ----------------------------------------------------------------

    def map_path(self, sha256: str) -> Path | None:
        """The saved topic map of a log, or None."""
        if not _SHA.match(sha256):
            raise WorkspaceError(sha256[:12], "not a sha256 digest")
        p = self.root / "maps" / f"{sha256}.toml"
        return p if p.is_file() else None

    def save_map(self, sha256: str, toml_text: str) -> Path:
        """Check a topic map (TOML) with the log layer's parser and save it for a log."""
        from uuvlab.logs import parse_map

        if not _SHA.match(sha256):
            raise WorkspaceError(sha256[:12], "not a sha256 digest")
        dest = self.root / "maps" / f"{sha256}.toml"
        parse_map(toml_text, dest)  # raises TopicMapError naming the problem
        return write_text_atomic(dest, toml_text)

    def clear_map(self, sha256: str) -> None:
        """Drop a saved topic map (the log is read with the guessed map again)."""
        p = self.map_path(sha256)
        if p is not None:
            _unlink(p)


def _as_stream(data: bytes | BinaryIO) -> BinaryIO:
    import io

    if isinstance(data, (bytes, bytearray, memoryview)):
        return io.BytesIO(bytes(data))
    if data.seekable():  # a stream read before (Streamlit re-hands the same upload) starts over
        data.seek(0)
    return data


def _mb(n: int) -> str:
    return f"{n / 1024**2:g} MB"


def _unlink(p: Path) -> None:
    try:
        p.unlink()
    except FileNotFoundError:
        pass


__all__ = [
    "DEFAULT_MAX_UPLOAD_BYTES",
    "LogEntry",
    "Workspace",
    "WorkspaceError",
    "default_root",
    "repo_root",
    "safe_name",
]
