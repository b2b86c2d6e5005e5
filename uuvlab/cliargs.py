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
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias

from uuvlab.errors import UsageError

if TYPE_CHECKING:  # the registrars stay light: the onboard config only for typing
    from uuvlab.onboard import ControllerConfig

# A string: argparse's subparsers action is generic only to type checkers.
Subparsers: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"

#: a --config file larger than this is no controller config (read whole otherwise)
CONFIG_MAX_BYTES = 1 << 20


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
            raise UsageError(f"--tolerance {item!r}: {value!r} is not a number") from None
        if not tol >= 0:
            raise UsageError(f"--tolerance {item!r}: must be >= 0")
        out[name] = tol
    return out


def load_config_file(path: Path) -> ControllerConfig:
    """A ControllerConfig from a JSON or TOML file (bare, or under a "controller" key)."""
    from uuvlab.errors import ConfigError
    from uuvlab.onboard import ControllerConfig

    kind = "TOML" if path.suffix.lower() == ".toml" else "JSON"
    try:
        with path.open("rb") as fh:
            raw = fh.read(CONFIG_MAX_BYTES + 1)
    except OSError as err:
        raise UsageError(f"--config {path}: cannot read: {err.strerror or err}") from err
    if len(raw) > CONFIG_MAX_BYTES:
        raise UsageError(f"--config {path}: larger than {CONFIG_MAX_BYTES} bytes: no controller config")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise UsageError(f"--config {path}: not UTF-8 text (a binary file?), expected {kind}") from None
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
