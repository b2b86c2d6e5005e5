"""``open_log`` and ``open_raw``: dispatch by content to the readers, then build or load a MissionLog."""

from __future__ import annotations

import hashlib
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

from . import cache as _cache
from .build import build_mission
from .detect import ZIP, detect
from .errors import LogFormatError, PathLike
from .model import MissionLog
from .readers.base import RawLog
from .readers.registry import open_kind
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


@contextmanager
def _opened(p: Path, kind: str) -> Iterator[tuple[RawLog, str | None]]:
    """The RawLog of ``p`` of ``kind`` (a zip unpacked first) and the format to show (``zip:<format>``).

    The RawLog is closed (and a zip's folder removed) when the block ends.
    """
    if kind == ZIP:
        with extracted(p) as inner:
            raw = open_kind(inner, detect(inner))
            try:
                yield raw, f"zip:{raw.format}"
            finally:
                raw.close()
        return
    raw = open_kind(p, kind)
    try:
        yield raw, None
    finally:
        raw.close()


@contextmanager
def open_raw(path: PathLike) -> Iterator[RawLog]:
    """The raw layer of any log (zip included): connections and undecoded messages in file order."""
    p = Path(path)
    with _opened(p, detect(p)) as (raw, _):
        yield raw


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
    kind = detect(p)  # a path that is no log fails here, before any cache lookup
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
        with _opened(p, kind) as (raw, fmt):
            shown = p if fmt is not None else None
            log = build_mission(raw, tm, sha256="", msg_dirs=msg_dirs, shown_path=shown, fmt=fmt)
        sha = digest.result()
    log.meta = replace(log.meta, sha256=sha)
    if cache:
        key = _cache.cache_key(sha, tm, msg_dirs)
        if _cache.load(key, p) is None:  # another process may have stored it meanwhile
            _cache.store(key, log)
    return log
