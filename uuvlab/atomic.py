"""Writing a file whole or not at all: the one helper for every result uuvlab writes.

The text goes to a temporary name in the destination's folder (same file
system, so the rename is atomic), then ``os.replace`` puts it in place; on any
failure the temporary file is removed. A reader never sees half a file and an
interrupted write leaves no partial output. A replaced file keeps its mode (a
private report stays private). Whether an existing file may be replaced is the
caller's rule (it raises its own error before calling; ``uuvlab.cliargs.OutputGuard``
says which paths never may: the inputs).
Standard library only: the live vehicle node uses it under the system Python.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any


def _read_umask() -> int:
    # os.umask can only be read by setting it; done once at import, before any
    # threads (Streamlit's, Dask's) could create files in between.
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: The mode a new file gets here (0666 less the umask): the temporary file is
#: given it, since mkstemp makes 0600 and the rename would keep that, leaving
#: results others on the machine (CI, a web server) cannot read.
NEW_FILE_MODE = 0o666 & ~_read_umask()


def mode_for(path: Path) -> int:
    """The mode a file written at ``path`` gets: that of the file it replaces, else a new file's."""
    try:
        return os.stat(path).st_mode & 0o7777  # a replaced report stays as readable (or private) as it was
    except OSError:
        return NEW_FILE_MODE


def partial_beside(path: Path) -> tuple[int, str]:
    """A new temporary file beside ``path`` (same file system), with the mode ``mode_for`` gives.

    Returns the open descriptor and its name, as ``tempfile.mkstemp`` does.
    """
    folder = path.parent if str(path.parent) else Path(".")
    mode = mode_for(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=folder)
    os.fchmod(fd, mode)
    return fd, tmp


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8, newlines as given) to ``path`` atomically; return the path."""
    path = Path(path)
    fd, tmp = partial_beside(path)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return path


def write_json_atomic(path: str | Path, data: Any, *, indent: int = 1, sort_keys: bool = True) -> Path:
    """Write ``data`` as JSON to ``path`` atomically; values JSON cannot hold are written as strings."""
    return write_text_atomic(path, json.dumps(data, indent=indent, sort_keys=sort_keys, default=str))
