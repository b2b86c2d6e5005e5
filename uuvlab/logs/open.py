"""``open_log``: dispatch by content to the readers (``readers.registry.opened``), then build or load a MissionLog."""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from pathlib import Path

from . import cache as _cache
from .ardulog import modes_table
from .detect import check_log_path, detect
from .errors import LogFormatError, PathLike
from .ingest.build import build_mission
from .model import MissionLog
from .readers.registry import opened
from .topicmap import TopicMap, as_map


def sha256_of(path: PathLike) -> str:
    """sha256 of a file, or of a folder (its files' relative names and digests, sorted).

    Always computed from the bytes on disk: the log's identity is never
    remembered between processes (a cache can be damaged; the file is the truth).
    """
    p = check_log_path(path)
    if p.is_dir():
        h = hashlib.sha256()
        for f in sorted(x for x in p.rglob("*") if x.is_file()):
            h.update(str(f.relative_to(p)).encode() + b"\0" + sha256_of(f).encode() + b"\n")
        return h.hexdigest()
    h = hashlib.sha256()
    try:
        with p.open("rb") as fh:
            while chunk := fh.read(1 << 22):
                h.update(chunk)
    except OSError as err:
        raise LogFormatError(p, f"cannot be read: {err.strerror or err}") from err
    return h.hexdigest()


def open_log(
    path: PathLike,
    topic_map: TopicMap | PathLike | None = None,
    *,
    cache: bool = True,
    msg_dirs: Sequence[PathLike] = (),
    sha256: str | None = None,
) -> MissionLog:
    """Read any ROS 1 / ROS 2 / MCAP log (or a zip of one) into a MissionLog.

    ``topic_map``: a TopicMap, a TOML file, or None (the vehicle contract,
    with guesses for what the log lacks). ``cache=False`` bypasses the
    log cache. ``msg_dirs``: extra ``.msg`` folders for ROS 2 bags that
    carry no definitions. ``sha256``: the log's digest when the caller has
    just computed it with ``sha256_of`` in this process (the campaign worker
    does, for its skip check), so the file is not hashed twice; never a
    remembered value. Without it the file is hashed here (once per process while
    its inode, size, mtime and ctime stay the same: ``cache.file_sha256``).
    """
    p = Path(path)
    kind = detect(p)  # a path that is no log fails here, before any cache lookup
    tm = as_map(topic_map)
    if not cache:
        # Hash in a thread while the log is read (hashlib releases the GIL),
        # so naming the log costs no extra time on a multi-core machine.
        with ThreadPoolExecutor(max_workers=1) as pool:
            digest = pool.submit(sha256_of, p) if sha256 is None else None
            log = _read(p, kind, tm, msg_dirs)
            log.meta = replace(log.meta, sha256=digest.result() if digest is not None else str(sha256))
        return log
    sha = _cache.file_sha256(p, sha256_of) if sha256 is None else sha256
    key = _cache.cache_key(sha, tm, msg_dirs)
    hit = _cache.load(key, p, sha256=sha)
    if hit is not None:
        hit.modes_reader = modes_table
        return hit
    log = _read(p, kind, tm, msg_dirs)
    log.meta = replace(log.meta, sha256=sha)
    if _cache.load(key, p, sha256=sha) is None:  # another process may have stored it meanwhile
        _cache.store(key, log)
    return log


def _read(p: Path, kind: str, tm: TopicMap | None, msg_dirs: Sequence[PathLike]) -> MissionLog:
    """The MissionLog of ``p`` read from the file (its sha256 still empty)."""
    with opened(p, kind) as (raw, fmt):
        shown = p if fmt is not None else None
        log = build_mission(raw, tm, sha256="", msg_dirs=msg_dirs, shown_path=shown, fmt=fmt)
    log.modes_reader = modes_table  # an ArduPilot log's modes, read from the file when first asked
    return log
