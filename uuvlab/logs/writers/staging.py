"""Never overwrite, never half-write: outputs are built beside the target and
moved into place only when complete.

A log is written into a private temporary folder created next to the target
(same filesystem, so the final move is a rename), under the target's own
name: a rosbag2 directory names its storage file after itself, so building
``.name.partial-XXXX/name/`` keeps the final names right. On success a file is
hard-linked into place (``link`` fails if the name appeared meanwhile, where
``os.replace`` would silently overwrite it) and a directory renamed; on any
exception the temporary folder is removed.
"""

from __future__ import annotations

import errno
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from uuvlab.logs.errors import LogWriteError, OutputExistsError


def check_free(path: Path) -> None:
    """Raise OutputExistsError if ``path`` exists (a dangling symlink counts)."""
    if path.exists() or path.is_symlink():
        raise OutputExistsError(path, "exists already; uuvlab never overwrites a log (choose another path)")


@contextmanager
def staged_output(path: Path) -> Iterator[Path]:
    """Yield a temporary path to write the log at; publish it at ``path`` on success.

    The yielded path does not exist yet (writers create it). Raises
    OutputExistsError if ``path`` exists before or appears during the write,
    LogWriteError if the parent folder is missing.
    """
    check_free(path)
    parent = path.parent
    if not parent.is_dir():
        raise LogWriteError(path, f"folder {parent} does not exist")
    try:
        tmpdir = Path(tempfile.mkdtemp(prefix=f".{path.name}.partial-", dir=parent))
    except OSError as err:
        raise LogWriteError(path, f"cannot create a temporary folder beside it: {err}") from err
    try:
        staged = tmpdir / path.name
        yield staged
        _publish(staged, path)
    finally:
        shutil.rmtree(tmpdir, ignore_errors=True)


def _publish(staged: Path, path: Path) -> None:
    """Move the finished ``staged`` output to ``path`` without ever replacing anything."""
    if not staged.exists():
        raise LogWriteError(path, "the writer produced no output")
    check_free(path)
    try:
        if staged.is_dir():
            # rename() onto an existing empty folder would succeed: check_free above guards that.
            os.rename(staged, path)
        else:
            os.link(staged, path)
    except FileExistsError as err:
        raise OutputExistsError(path, "appeared while the log was being written; not overwriting") from err
    except OSError as err:
        if staged.is_file() and err.errno in (errno.EXDEV, errno.EPERM, errno.EOPNOTSUPP):  # no hard links here
            _publish_copy(staged, path)
            return
        raise LogWriteError(path, f"cannot move the finished log into place: {err}") from err


def _publish_copy(staged: Path, path: Path) -> None:
    """Fallback for filesystems without hard links: exclusive-create, then rename over it."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError as err:
        raise OutputExistsError(path, "appeared while the log was being written; not overwriting") from err
    os.close(fd)
    # The empty placeholder is ours: replacing it publishes the complete file atomically.
    os.replace(staged, path)
