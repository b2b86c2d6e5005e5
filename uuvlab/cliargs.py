"""The command-line arguments more than one verb takes, parsed once: ``--set``, ``--tolerance``,
``--config``, ``--json``, and the type of argparse's subparsers every verb registrar receives.

Its own layer, just above ``uuvlab.errors`` (DESIGN 1): the verbs of logs, replay, resim,
campaign and report all parse these, so the parsing sits below every one of them and
needs nothing but the standard library, the error tree and the onboard config
(``--config`` is a ``ControllerConfig``). What a verb knows and this module does not (the
signals a ``--tolerance`` may name: replay's compared signals) comes in as an argument.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import stat
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias

from uuvlab.errors import InputFileError, OutputIsInputError, UsageError

if TYPE_CHECKING:  # the registrars stay light: the onboard config only for typing
    from uuvlab.onboard import ControllerConfig

# A string: argparse's subparsers action is generic only to type checkers.
Subparsers: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"

#: a --config file larger than this is no controller config (read whole otherwise)
CONFIG_MAX_BYTES = 1 << 20
#: the cap on every other text input (topic maps, campaign.toml, check.toml, --baseline): the
#: largest real one is a few kB; a check --json baseline of 10,000 logs is about 4 MB
TEXT_MAX_BYTES = 16 << 20
#: quoted user input in a message is cut to this many characters (a 160 KB value is no message)
QUOTE_MAX_CHARS = 80


def quoted(text: str) -> str:
    """``text`` as a message quotes it: repr, cut to ``QUOTE_MAX_CHARS`` with its length said."""
    if len(text) <= QUOTE_MAX_CHARS:
        return repr(text)
    return f"{text[:QUOTE_MAX_CHARS]!r}... ({len(text)} characters)"


def require_regular(path: Path, what: str) -> os.stat_result:
    """``path``'s stat when it is a regular file; an InputFileError otherwise.

    Checked before any open: opening a FIFO blocks until a writer comes, and a device
    (``/dev/zero``) or ``/proc`` file has no end or no size to trust.
    """
    try:
        st = os.stat(path)
    except OSError as err:
        raise InputFileError(what, path, f"cannot read: {err.strerror or err}") from err
    if not stat.S_ISREG(st.st_mode):
        raise InputFileError(what, path, "not a regular file (a FIFO, device or socket is never read)")
    return st


def require_inside(path: Path, folder: Path, what: str) -> Path:
    """``path`` resolved (symlinks followed) when it lies inside ``folder``; an InputFileError otherwise.

    A campaign names its files relative to its folder: an absolute path, ``../`` or a symlink
    leading out would let an uploaded campaign read the server's files.
    """
    real, root = path.resolve(), folder.resolve()
    if real != root and root not in real.parents:
        raise InputFileError(what, path, f"outside the folder {folder} (files a campaign names must be inside it)")
    return real


def read_text_input(path: Path, what: str, max_bytes: int = TEXT_MAX_BYTES) -> str:
    """The UTF-8 text of a small input file, refused (one line) when it is not a regular file or too large."""
    require_regular(path, what)
    try:
        # O_NONBLOCK: were the file swapped for a FIFO after the stat, the open still returns
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        with os.fdopen(fd, "rb") as fh:
            raw = fh.read(max_bytes + 1)
    except OSError as err:
        raise InputFileError(what, path, f"cannot read: {err.strerror or err}") from err
    if len(raw) > max_bytes:
        raise InputFileError(what, path, f"larger than {max_bytes} bytes: not a file of this kind")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise InputFileError(what, path, f"not UTF-8 text (byte {err.start}): a binary file?") from None


def add_set_argument(p: argparse.ArgumentParser, help_text: str) -> None:
    """``--set KEY=VALUE`` (repeatable, into ``args.overrides``), as every what-if verb takes it."""
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help=help_text)


def _value(text: str) -> Any:
    """A --set value: JSON when it parses (numbers, true, lists), else the bare text."""
    try:
        return json.loads(text)
    except ValueError:
        return text  # a bare word such as paper or exact
    except RecursionError:
        raise UsageError(f"--set value {text[:20]!r}...: nested too deeply") from None


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """``["pid.kp=0.6", "planner.rule=paper"]`` -> ``{"pid.kp": 0.6, "planner.rule": "paper"}``."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise UsageError(f"--set {item!r}: expected KEY=VALUE, e.g. pid.kp=0.6")
        out[key.strip()] = _value(value.strip())
    return out


def tolerance_names(signals: Mapping[str, Sequence[str]]) -> set[str]:
    """The names ``--tolerance`` takes for ``signals`` (table -> its signals): each bare and as ``table.signal``."""
    return {n for table, names in signals.items() for s in names for n in (s, f"{table}.{s}")}


def parse_tolerances(items: list[str], signals: Mapping[str, Sequence[str]]) -> dict[str, float]:
    """``["1e-9", "yaw_moment_nm=1e-6"]`` -> ``{"*": 1e-9, "yaw_moment_nm": 1e-6}``.

    ``signals``: the compared signals by table (``uuvlab.replay.comparison.SIGNALS``); a name
    outside them is refused, the known ones listed.
    """
    out: dict[str, float] = {}
    known: set[str] | None = None
    for item in items:
        key, sep, value = item.rpartition("=")
        name = key.strip() if sep else "*"
        if name != "*":
            known = tolerance_names(signals) if known is None else known
            if name not in known:
                listed = ", ".join(f"{t}.{s}" for t, names in signals.items() for s in names)
                raise UsageError(f"--tolerance {item!r}: unknown signal {name!r} (known: {listed})")
        try:
            tol = float(value)
        except ValueError:
            raise UsageError(f"--tolerance {quoted(item)}: {quoted(value)} is not a number") from None
        if not 0 <= tol < math.inf:  # an infinite tolerance would pass every replay
            raise UsageError(f"--tolerance {quoted(item)}: must be a finite number >= 0")
        out[name] = tol
    return out


def load_config_file(path: Path) -> ControllerConfig:
    """A ControllerConfig from a JSON or TOML file (bare, or under a "controller" key)."""
    from uuvlab.errors import ConfigError
    from uuvlab.onboard import ControllerConfig

    kind = "TOML" if path.suffix.lower() == ".toml" else "JSON"
    text = read_text_input(path, "--config", CONFIG_MAX_BYTES)
    try:
        data = tomllib.loads(text) if kind == "TOML" else json.loads(text)
    except ValueError as err:  # tomllib.TOMLDecodeError and json's errors are ValueErrors
        raise UsageError(f"--config {path}: not valid {kind}: {err}") from err
    except RecursionError:
        raise UsageError(f"--config {path}: nested too deeply to be a controller config") from None
    if isinstance(data, dict) and "controller" in data:
        data = data["controller"]
    try:
        return ControllerConfig.from_dict(data)
    except ConfigError as err:
        raise UsageError(f"--config {path}: {err}") from err


def check_json_out(path: Path) -> None:
    """A ``--json`` target that can be written: not a folder, in a folder that exists (checked before the work)."""
    if path.is_dir():
        raise UsageError(f"--json {path}: is a folder (name a file)")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise UsageError(f"--json {path}: folder {folder} does not exist")


def _bag_folder_of(file: Path) -> Path | None:
    """The ROS 2 bag folder a file belongs to (its folder holds a metadata.yaml), else None."""
    return file.parent if (file.parent / "metadata.yaml").is_file() else None


@dataclass(frozen=True)
class OutputGuard:
    """What a verb's outputs may never touch: its input files, anything inside an input bag folder,
    and the results database (``--force`` or not). Built from the inputs before any work.
    """

    #: resolved input files (logs, zips, settings files)
    files: tuple[Path, ...] = ()
    #: resolved input folders (ROS 2 bags: a bag's storage file is its bag)
    folders: tuple[Path, ...] = ()
    database: Path | None = None

    @classmethod
    def of(cls, inputs: Iterable[str | Path | None], database: str | Path | None = None) -> OutputGuard:
        """The guard of ``inputs`` (logs as given: files or bag folders; None entries skipped)."""
        files: list[Path] = []
        folders: list[Path] = []
        for given in inputs:
            if given is None:
                continue
            real = Path(given).resolve()
            if real.is_dir():
                folders.append(real)
                continue
            files.append(real)
            bag = _bag_folder_of(real)
            if bag is not None:
                folders.append(bag)
        db = Path(database).resolve() if database is not None else None
        return cls(tuple(files), tuple(folders), db)

    def check(self, flag: str, out: str | Path | None) -> None:
        """Refuse ``out`` (OutputIsInputError) when writing it would change an input."""
        if out is None:
            return
        real = Path(out).resolve()
        for f in self.files:
            if real == f or (real.exists() and f.exists() and os.path.samefile(real, f)):
                raise OutputIsInputError(flag, out, f"is the input {f}")
        for d in self.folders:
            if real == d or d in real.parents:
                raise OutputIsInputError(flag, out, f"is inside the input bag folder {d}")
        db = self.database
        if db is not None and real in (db, db.with_name(db.name + ".wal")):
            raise OutputIsInputError(flag, out, "is the results database")
