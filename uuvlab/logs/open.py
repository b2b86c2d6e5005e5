"""``open_log`` and ``open_raw``: dispatch by content to the readers, then build or load a MissionLog."""

from __future__ import annotations

import hashlib
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

from . import cache as _cache
from .detect import MCAP, ROS1, ROS2_DIR, SQLITE, ZIP, ZSTD, detect
from .errors import LogFormatError, PathLike
from .mission import build_mission
from .model import MissionLog
from .readers.base import RawLog
from .readers.mcap import open_mcap
from .readers.ros1 import open_ros1
from .readers.rosbag2 import open_rosbag2
from .safezip import extracted
from .topicmap import TopicMap, as_map


def sha256_of(path: PathLike, *, remember: bool = False) -> str:
    """sha256 of a file, or of a folder (its files' relative names and digests, sorted).

    ``remember``: reuse / record digests in the cache folder, keyed by each
    file's inode, size, mtime and ctime (any write changes the ctime), so a
    cached open does not re-read a large log just to name it.
    """
    p = Path(path)
    if p.is_dir():
        h = hashlib.sha256()
        for f in sorted(x for x in p.rglob("*") if x.is_file()):
            h.update(str(f.relative_to(p)).encode() + b"\0" + sha256_of(f, remember=remember).encode() + b"\n")
        return h.hexdigest()
    if remember:
        known = _cache.known_digest(p)
        if known is not None:
            return known
        digest = sha256_of(p)
        _cache.remember_digest(p, digest)
        return digest
    h = hashlib.sha256()
    try:
        with p.open("rb") as fh:
            while chunk := fh.read(1 << 22):
                h.update(chunk)
    except OSError as err:
        raise LogFormatError(p, f"cannot be read: {err.strerror or err}") from err
    return h.hexdigest()


def known_sha256(path: PathLike) -> str | None:
    """The sha256 of ``path`` if every file of it has a remembered, still valid digest; else None."""
    p = Path(path)
    if p.is_dir():
        h = hashlib.sha256()
        for f in sorted(x for x in p.rglob("*") if x.is_file()):
            d = _cache.known_digest(f)
            if d is None:
                return None
            h.update(str(f.relative_to(p)).encode() + b"\0" + d.encode() + b"\n")
        return h.hexdigest()
    return _cache.known_digest(p)


def _open_kind(p: Path, kind: str) -> RawLog:
    if kind == ROS1:
        return open_ros1(p)
    if kind == MCAP:
        return open_mcap(p)
    if kind in (SQLITE, ZSTD, ROS2_DIR):
        return open_rosbag2(p)
    raise LogFormatError(p, f"cannot be opened as {kind}")


@contextmanager
def open_raw(path: PathLike) -> Iterator[RawLog]:
    """The raw layer of any log (zip included): connections and undecoded messages in file order."""
    p = Path(path)
    kind = detect(p)
    if kind == ZIP:
        with extracted(p) as inner:
            raw = _open_kind(inner, detect(inner))
            try:
                yield raw
            finally:
                raw.close()
        return
    raw = _open_kind(p, kind)
    try:
        yield raw
    finally:
        raw.close()


def open_log(
    path: PathLike,
    topic_map: TopicMap | PathLike | None = None,
    *,
    cache: bool = True,
    msg_dirs: Sequence[PathLike] = (),
) -> MissionLog:
    """Read any ROS 1 / ROS 2 / MCAP log (or a zip of one) into a MissionLog.

    ``topic_map``: a TopicMap, a TOML file, or None (the vehicle contract,
    with guesses for what the log lacks). ``cache=False`` bypasses the
    Parquet cache. ``msg_dirs``: extra ``.msg`` folders for ROS 2 bags that
    carry no definitions.
    """
    p = Path(path)
    kind = detect(p)
    tm = as_map(topic_map)
    if cache:
        known = known_sha256(p)
        if known is not None:
            hit = _cache.load(_cache.cache_key(known, tm, msg_dirs), p)
            if hit is not None:
                return hit
    # Not cached: hash in a thread while the log is read (hashlib releases the
    # GIL), so naming the log costs no extra time on a multi-core machine.
    with ThreadPoolExecutor(max_workers=1) as pool:
        digest = pool.submit(sha256_of, p, remember=cache)
        if kind == ZIP:
            with extracted(p) as inner:
                raw = _open_kind(inner, detect(inner))
                try:
                    log = build_mission(raw, tm, sha256="", msg_dirs=msg_dirs, shown_path=p, fmt=f"zip:{raw.format}")
                finally:
                    raw.close()
        else:
            raw = _open_kind(p, kind)
            try:
                log = build_mission(raw, tm, sha256="", msg_dirs=msg_dirs)
            finally:
                raw.close()
        sha = digest.result()
    log.meta = replace(log.meta, sha256=sha)
    if cache:
        key = _cache.cache_key(sha, tm, msg_dirs)
        if _cache.load(key, p) is None:  # another process may have stored it meanwhile
            _cache.store(key, log)
    return log
