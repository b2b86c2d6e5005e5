"""Which log format a path holds, decided by content (magic bytes), not by suffix.

A suffix only breaks ties the content cannot: a directory is a rosbag2 bag
when it holds ``metadata.yaml`` or storage files.
"""

from __future__ import annotations

import stat
from pathlib import Path
from typing import Final, Literal

from .errors import LogFormatError, PathLike

ROS1_MAGIC = b"#ROSBAG V2.0\n"
MCAP_MAGIC = b"\x89MCAP0\r\n"
SQLITE_MAGIC = b"SQLite format 3\x00"
ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"
ZIP_MAGICS: tuple[bytes, ...] = (b"PK\x03\x04", b"PK\x05\x06")
#: an ArduPilot DataFlash log opens with a record header (0xA3 0x95) of its FMT record (type 0x80)
DATAFLASH_MAGIC = b"\xa3\x95\x80"
#: MAVLink packet start bytes (v2, v1)
MAVLINK_STX = (0xFD, 0xFE)
#: a tlog record's time (UNIX microseconds) lies between 2000 and 2100
_TLOG_US = (946_684_800_000_000, 4_102_444_800_000_000)

#: The kinds ``detect`` returns: a closed set, typed (each constant is its own Literal).
LogKind = Literal["ros1", "mcap", "sqlite3", "zstd", "zip", "ros2-dir", "dataflash", "tlog"]
ROS1: Final = "ros1"
MCAP: Final = "mcap"
SQLITE: Final = "sqlite3"
ZSTD: Final = "zstd"
ZIP: Final = "zip"
ROS2_DIR: Final = "ros2-dir"
DATAFLASH: Final = "dataflash"
TLOG: Final = "tlog"

STORAGE_SUFFIXES = (".db3", ".mcap", ".db3.zstd", ".mcap.zstd")
#: File endings searched for in folders and accepted as uploads: logs and zipped ROS 2 bag folders.
LOG_SUFFIXES = (".bag", ".mcap", ".db3", ".zip", ".BIN", ".bin", ".tlog")
#: what each accepted ending is, in words (every one of LOG_SUFFIXES, by its lower case)
SUFFIX_NAMES = {
    ".bag": "ROS 1",
    ".mcap": "MCAP",
    ".db3": "ROS 2 sqlite3",
    ".bin": "ArduPilot DataFlash",
    ".tlog": "MAVLink telemetry",
    ".zip": "a zip of a ROS 2 bag folder",
}


def accepted_logs() -> str:
    """Every accepted log ending in words, from LOG_SUFFIXES (the uploader's label, the CLI's help)."""
    seen: dict[str, list[str]] = {}
    for suffix in LOG_SUFFIXES:
        seen.setdefault(suffix.lower(), []).append(suffix)
    parts = [f"{SUFFIX_NAMES[k]} {' / '.join(v)}" for k, v in seen.items() if k != ".zip"]
    return ", ".join(parts) + (f", or {SUFFIX_NAMES['.zip']} (.zip)" if ".zip" in seen else "")


def read_magic(path: Path, size: int = 16) -> bytes:
    """The first ``size`` bytes of a file (fewer when the file is shorter)."""
    try:
        with path.open("rb") as f:
            return f.read(size)
    except OSError as err:
        raise LogFormatError(path, f"cannot be read: {err.strerror or err}") from err


def kind_of_bytes(head: bytes) -> LogKind | None:
    """The kind of a file whose first bytes are ``head``, or None if unknown."""
    if head.startswith(ROS1_MAGIC):
        return ROS1
    if head.startswith(MCAP_MAGIC):
        return MCAP
    if head.startswith(SQLITE_MAGIC):
        return SQLITE
    if head.startswith(ZSTD_MAGIC):
        return ZSTD
    if any(head.startswith(m) for m in ZIP_MAGICS):
        return ZIP
    if head.startswith(DATAFLASH_MAGIC):
        return DATAFLASH
    if _is_tlog(head):
        return TLOG
    return None


def _is_tlog(head: bytes) -> bool:
    """Whether ``head`` opens like a tlog: a plausible 8-byte big-endian UNIX time, then a MAVLink packet."""
    if len(head) < 10 or head[8] not in MAVLINK_STX:
        return False
    return _TLOG_US[0] <= int.from_bytes(head[:8], "big") < _TLOG_US[1]


def storage_files(folder: Path) -> list[Path]:
    """The rosbag2 storage files directly inside ``folder``, in split order."""

    def split_key(p: Path) -> tuple[str, int, str]:
        # name_0.db3, name_1.db3, ..., name_10.db3: numeric order, not text order
        stem = p.name.split(".", 1)[0]
        base, _, num = stem.rpartition("_")
        return (base, int(num), p.name) if num.isdigit() else (stem, -1, p.name)

    found = [p for p in folder.iterdir() if p.is_file() and p.name.endswith(STORAGE_SUFFIXES)]
    return sorted(found, key=split_key)


def check_log_path(path: PathLike) -> Path:
    """``path`` when it is a folder or a regular file; a LogFormatError otherwise (before any open).

    Opening a FIFO blocks until a writer comes and a device has no end: neither is ever opened.
    Symlinks are followed (a linked log is read as the file it names).
    """
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise LogFormatError(p, "does not exist") from None
    except OSError as err:
        raise LogFormatError(p, f"cannot be read: {err.strerror or err}") from err
    if not (stat.S_ISDIR(st.st_mode) or stat.S_ISREG(st.st_mode)):
        raise LogFormatError(p, "is not a regular file (a FIFO, device or socket is never opened)")
    return p


def detect(path: PathLike) -> LogKind:
    """The kind of log at ``path``: one of ros1, mcap, sqlite3, zstd, zip, ros2-dir, dataflash, tlog.

    Raises ``LogFormatError`` naming the path when it is missing, empty, or of
    no kind uuvlab reads.
    """
    p = check_log_path(path)
    if p.is_dir():
        if (p / "metadata.yaml").is_file() or storage_files(p):
            return ROS2_DIR
        raise LogFormatError(p, "is a folder without metadata.yaml or rosbag2 storage files (.db3, .mcap)")
    if not p.exists():
        raise LogFormatError(p, "does not exist")
    if not p.is_file():
        raise LogFormatError(p, "is not a regular file")
    head = read_magic(p)
    if not head:
        raise LogFormatError(p, "is empty (0 bytes)")
    kind = kind_of_bytes(head)
    if kind is None:
        shown = head[:8]
        raise LogFormatError(
            p, f"is not a ROS 1 bag, rosbag2 storage, MCAP, zip, DataFlash or tlog file (starts with {shown!r})"
        )
    return kind
