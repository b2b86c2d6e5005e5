"""Safe extraction of a zipped log: nothing outside the target, bounded size and count.

Every entry is checked before anything is written: absolute paths, ``..``
components, drive letters, symlinks (by their Unix mode bits), encrypted
entries, too many entries or too many bytes refuse the whole archive. The
log inside is checked too: a rosbag2 folder's metadata.yaml must be valid
and name only files inside that folder (``readers.metadata.check_folder``),
so an archive cannot make the reader open a file elsewhere on the machine.
"""

from __future__ import annotations

import shutil
import stat
import tempfile
import zipfile
import zlib
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path, PurePosixPath

from .errors import LogCorruptError, LogFormatError, PathLike, UnsafeArchiveError

MAX_FILES = 1000
MAX_TOTAL_BYTES = 8 * 1024**3
MAX_RATIO = 200  # uncompressed / compressed: beyond this it is a zip bomb, not a log


def _check(zf: zipfile.ZipFile, src: Path, max_files: int, max_bytes: int) -> None:
    infos = zf.infolist()
    if len(infos) > max_files:
        raise UnsafeArchiveError(src, f"zip holds {len(infos)} entries, more than the limit of {max_files}")
    total = 0
    for info in infos:
        name = info.filename
        pure = PurePosixPath(name.replace("\\", "/"))
        if name.startswith(("/", "\\")) or pure.is_absolute() or (len(name) > 1 and name[1] == ":"):
            raise UnsafeArchiveError(src, f"zip entry {name!r} has an absolute path")
        if ".." in pure.parts:
            raise UnsafeArchiveError(src, f"zip entry {name!r} points outside the archive ('..')")
        if info.flag_bits & 0x1:
            raise UnsafeArchiveError(src, f"zip entry {name!r} is encrypted: password-protected archives are not read")
        mode = info.external_attr >> 16
        if stat.S_ISLNK(mode):
            raise UnsafeArchiveError(src, f"zip entry {name!r} is a symbolic link")
        kind = stat.S_IFMT(mode)  # 0 when the archiver stored permissions only
        if kind and kind not in (stat.S_IFREG, stat.S_IFDIR):
            raise UnsafeArchiveError(src, f"zip entry {name!r} is not a regular file or folder")
        total += info.file_size
        if info.compress_size and info.file_size > MAX_RATIO * max(info.compress_size, 1024):
            raise UnsafeArchiveError(
                src, f"zip entry {name!r} expands {info.file_size / info.compress_size:.0f}x: refused"
            )
    if total > max_bytes:
        raise UnsafeArchiveError(src, f"zip expands to {total} bytes, more than the limit of {max_bytes}")


def extract_zip(
    src: PathLike, target: PathLike, *, max_files: int = MAX_FILES, max_bytes: int = MAX_TOTAL_BYTES
) -> Path:
    """Extract ``src`` into the folder ``target`` (created) after checking every entry."""
    s, t = Path(src), Path(target)
    try:
        with zipfile.ZipFile(s) as zf:
            _check(zf, s, max_files, max_bytes)
            t.mkdir(parents=True, exist_ok=True)
            root = t.resolve()
            written = 0
            for info in zf.infolist():
                dest = (root / info.filename).resolve()
                if root != dest and root not in dest.parents:
                    raise UnsafeArchiveError(s, f"zip entry {info.filename!r} resolves outside the target")
                if info.is_dir():
                    dest.mkdir(parents=True, exist_ok=True)
                    continue
                dest.parent.mkdir(parents=True, exist_ok=True)
                with zf.open(info) as fi, dest.open("wb") as fo:
                    while chunk := fi.read(1 << 20):
                        written += len(chunk)
                        if written > max_bytes:  # the header sizes lied
                            raise UnsafeArchiveError(s, f"zip expands beyond {max_bytes} bytes")
                        fo.write(chunk)
    except zipfile.BadZipFile as err:
        raise LogCorruptError(s, f"damaged zip archive: {err}") from err
    except (zipfile.LargeZipFile, NotImplementedError, EOFError, OSError, ValueError, RuntimeError, zlib.error) as err:
        if isinstance(err, UnsafeArchiveError):
            raise
        raise LogCorruptError(s, f"zip archive cannot be extracted: {type(err).__name__}: {err}") from err
    return t


def log_inside(folder: Path, src: Path) -> Path:
    """The one log an extracted archive holds (a file, or a rosbag2 folder, its metadata checked)."""
    log = _find_log(folder, src)
    if log.is_dir() and (log / "metadata.yaml").is_file():
        from .readers.metadata import check_folder

        try:
            check_folder(log)
        except LogFormatError as err:
            inner = (log / "metadata.yaml").relative_to(folder)
            raise UnsafeArchiveError(src, f"{inner}: {err.problem}") from err
    return log


def _find_log(folder: Path, src: Path) -> Path:
    from .detect import detect, storage_files

    cur = folder
    while True:
        if (cur / "metadata.yaml").is_file():
            return cur
        entries = [p for p in cur.iterdir() if not p.name.startswith(("__MACOSX", "."))]
        if len(entries) == 1:
            if entries[0].is_dir():
                cur = entries[0]
                continue
            return entries[0]
        break
    files = [p for p in entries if p.is_file()]
    if files and set(storage_files(cur)) == set(files) and len(files) == len(entries):
        return cur  # the split files of one bag without metadata.yaml
    logs = []
    for p in entries:
        try:
            detect(p)
            logs.append(p)
        except Exception:  # noqa: BLE001 - not a log: skip it
            continue
    if len(logs) == 1:
        return logs[0]
    if not logs:
        raise UnsafeArchiveError(src, "zip holds no log (no .bag, .mcap, .db3 or rosbag2 folder)")
    raise UnsafeArchiveError(src, f"zip holds {len(logs)} logs ({', '.join(p.name for p in logs)}): give one")


@contextmanager
def extracted(src: PathLike) -> Iterator[Path]:
    """Extract a zipped log to a temporary folder; yield the log inside; clean up after."""
    tmp = Path(tempfile.mkdtemp(prefix="uuvlab-zip-"))
    try:
        extract_zip(src, tmp / "x")
        yield log_inside(tmp / "x", Path(src))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
