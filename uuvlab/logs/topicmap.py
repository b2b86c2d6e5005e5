"""Topic maps: where each MissionLog signal lives in a log, as TOML.

A map has one table per signal (``heading``, ``target``, ``plan``,
``control``, ``thrusters``, ``ground_truth``, ``config``) and an array of
tables ``[[ranges]]`` (one per probe topic, or one topic carrying all
probes). Each names a ``topic`` and, for the value signals, a ``field``
path (``heading_deg``, ``orientation``, ``data[2]``), a ``convert``er and
where the ``stamp`` comes from (``header`` or ``log_time``); ``[[thrusters]]``
may say the ``unit`` of its values (``N``, ``normalised``, ``pwm_us``). The default is
the vehicle contract (DESIGN 4); ``uuvlab.logs.guess.guess_map`` fills what
a foreign log lacks from types and names and says what it guessed.
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from uuvlab.onboard import PROBES
from uuvlab.onboard.messages import UUV_MSGS

from . import columns, contract
from .errors import PathLike, TopicMapError
from .units import THRUST_UNITS

#: value converters for heading-like signals
CONVERTERS = (
    "none",
    "rad_to_deg",
    "enu_yaw_deg_to_heading",
    "enu_yaw_rad_to_heading",
    "enu_quat_to_heading",
    "ned_quat_to_heading",
    "magnetic_field_to_heading",
)
STAMPS = ("header", "log_time")
#: a topic map is a few hundred bytes; anything larger than this is not one (read no further)
MAP_MAX_BYTES = 1 << 20
_MSG_NAME = {cls: name for name, cls in UUV_MSGS.items()}
#: signals whose messages are uuv_msgs (fixed fields), and their types
FIXED: dict[str, str] = {
    **{table: f"uuv_msgs/msg/{_MSG_NAME[cls]}" for table, cls in columns.MESSAGE_TABLES.items()},
    "config": "std_msgs/msg/String",
}
VALUE_SIGNALS = ("heading", "target")
#: signals given as arrays of tables ([[ranges]] per probe topic, [[thrusters]] per thruster topic)
ARRAY_SIGNALS = ("ranges", "thrusters")
SIGNALS = ("ranges",) + VALUE_SIGNALS + tuple(FIXED)


@dataclass(frozen=True)
class SignalSource:
    """One place a signal is read from.

    ranges: ``probe`` for a per-probe topic, or ``probes`` (names in the order
    of the array ``field``) for all probes in one message; ``min_range_m`` /
    ``max_range_m`` are constants for messages that do not carry them
    (otherwise ``min_field`` / ``max_field``).
    """

    signal: str
    topic: str
    field: str = ""
    convert: str = "none"
    stamp: str = "header"
    probe: str = ""
    probes: tuple[str, ...] = ()
    min_field: str = ""
    max_field: str = ""
    min_range_m: float | None = None
    max_range_m: float | None = None
    #: thrusters from per-thruster topics: which one (1-4); 0 with a ``field``: an array of all four
    thruster: int = 0
    #: thrusters: the unit of the values (``units.THRUST_UNITS``: N, normalised, pwm_us, unknown);
    #: "" lets the reader and the type decide (``LogMeta.thrust_unit`` says what was decided)
    unit: str = ""

    def check(self, where: Path) -> None:
        """Raise TopicMapError when this entry is impossible."""
        name = f"[{self.signal}] topic {self.topic!r}"
        if self.signal not in SIGNALS:
            raise TopicMapError(where, f"unknown signal {self.signal!r} (known: {', '.join(SIGNALS)})")
        if not self.topic.startswith("/"):
            raise TopicMapError(where, f"{name}: topic must start with '/'")
        if self.convert not in CONVERTERS:
            raise TopicMapError(where, f"{name}: convert {self.convert!r} is not one of {', '.join(CONVERTERS)}")
        if self.stamp not in STAMPS:
            raise TopicMapError(where, f"{name}: stamp {self.stamp!r} is not one of {', '.join(STAMPS)}")
        if self.signal == "ranges":
            if bool(self.probe) == bool(self.probes):
                raise TopicMapError(where, f'{name}: give either probe = "..." or probes = [...]')
            for p in (self.probe,) if self.probe else self.probes:
                if p and p not in PROBES:
                    raise TopicMapError(where, f"{name}: probe {p!r} is not one of {', '.join(PROBES)}")
        elif self.probe or self.probes:
            raise TopicMapError(where, f"{name}: probe/probes only apply to [[ranges]]")
        if self.thruster and (self.signal != "thrusters" or not 1 <= self.thruster <= 4 or not self.field):
            raise TopicMapError(where, f"{name}: thruster = 1..4 applies to [[thrusters]] with a field")
        if self.unit and (self.signal != "thrusters" or self.unit not in THRUST_UNITS):
            units = ", ".join(THRUST_UNITS)
            raise TopicMapError(
                where, f"{name}: unit applies to [[thrusters]] and is one of {units}, not {self.unit!r}"
            )

    @property
    def foreign(self) -> bool:
        """A uuv_msgs signal (thrusters, ground truth) read from another type through a ``field``."""
        return bool(self.field) and self.signal in ("thrusters", "ground_truth")


@dataclass(frozen=True)
class TopicMap:
    """The signal sources of a log, plus what was guessed and what is missing."""

    sources: tuple[SignalSource, ...]
    guessed: tuple[str, ...] = ()
    missing: tuple[str, ...] = ()

    def for_signal(self, signal: str) -> tuple[SignalSource, ...]:
        """The sources of one signal."""
        return tuple(s for s in self.sources if s.signal == signal)

    def topics(self) -> tuple[str, ...]:
        """Every topic the map reads."""
        return tuple(dict.fromkeys(s.topic for s in self.sources))

    def key(self) -> str:
        """A stable text of the sources only (the cache key part)."""
        return json.dumps([_entry(s) for s in self.sources], sort_keys=True)

    def to_toml(self) -> str:
        """The map as TOML (what ``load_map`` reads back); guesses and gaps as comments."""
        lines: list[str] = ["# uuvlab topic map"]
        lines += [f"# guessed: {g}" for g in self.guessed]
        lines += [f"# missing: {m}" for m in self.missing]
        for s in self.sources:
            lines.append("")
            lines.append(f"[[{s.signal}]]" if s.signal in ARRAY_SIGNALS else f"[{s.signal}]")
            for k, v in _entry(s).items():
                if k != "signal":
                    lines.append(f"{k} = {_toml_value(v)}")
        return "\n".join(lines) + "\n"


def _entry(s: SignalSource) -> dict[str, object]:
    """The non-default fields of a source, in a fixed order."""
    out: dict[str, object] = {"signal": s.signal, "topic": s.topic}
    for name, default in (
        ("field", ""),
        ("convert", "none"),
        ("stamp", "header"),
        ("probe", ""),
        ("probes", ()),
        ("min_field", ""),
        ("max_field", ""),
        ("min_range_m", None),
        ("max_range_m", None),
        ("thruster", 0),
        ("unit", ""),
    ):
        v = getattr(s, name)
        if v != default:
            out[name] = list(v) if isinstance(v, tuple) else v
    return out


def toml_value(v: object) -> str:
    """A scalar or array as TOML text (strings as JSON strings, which TOML reads the same)."""
    return _toml_value(v)


def _toml_value(v: object) -> str:
    if isinstance(v, str):
        return json.dumps(v)  # a JSON string is a valid TOML basic string
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, float):
        return repr(v)
    return str(v)


#: keys whose value is a TOML string, and those whose value is a number
_TEXT_KEYS = ("topic", "field", "convert", "stamp", "probe", "min_field", "max_field", "unit")
_NUMBER_KEYS = ("min_range_m", "max_range_m")


def parse_map(text: str, where: PathLike = "<topic map>") -> TopicMap:
    """Parse a TOML topic map; unknown keys, values of the wrong type and impossible entries raise TopicMapError."""
    wpath = Path(where)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise TopicMapError(wpath, f"not valid TOML: {err}") from err
    except RecursionError as err:  # tomllib recurses once per nested array or inline table
        key, line = _deepest_key(text)
        raise TopicMapError(wpath, f"key {key!r} (line {line}) is nested too deeply to be a topic map value") from err
    known = {f for f in SignalSource.__dataclass_fields__ if f != "signal"}
    sources: list[SignalSource] = []
    for signal, body in doc.items():
        if signal not in SIGNALS:
            raise TopicMapError(wpath, f"unknown signal table [{signal}] (known: {', '.join(SIGNALS)})")
        entries = body if isinstance(body, list) else [body]
        if signal not in ARRAY_SIGNALS and len(entries) != 1:
            raise TopicMapError(wpath, f"[{signal}] must be a single table")
        for e in entries:
            if not isinstance(e, dict) or "topic" not in e:
                raise TopicMapError(wpath, f'[{signal}] needs topic = "/..."')
            bad = set(e) - known
            if bad:
                raise TopicMapError(wpath, f"[{signal}] unknown key(s): {', '.join(sorted(bad))}")
            kw: dict[str, Any] = {k: _typed(signal, k, v, wpath) for k, v in e.items()}
            try:
                src = SignalSource(signal=signal, **kw)
            except TypeError as err:
                raise TopicMapError(wpath, f"[{signal}] {err}") from err
            src.check(wpath)
            sources.append(src)
    units = {s.unit for s in sources if s.signal == "thrusters" and s.unit}
    if len(units) > 1:  # one thrusters table, one unit
        raise TopicMapError(wpath, f"[[thrusters]] name different units ({', '.join(sorted(units))}): give one")
    return TopicMap(tuple(sources))


def _typed(signal: str, key: str, value: object, where: Path) -> object:
    """``value`` of ``key`` checked for its type (probes as a tuple, the limits as floats)."""
    name = f"[{signal}] {key}"
    if key in _TEXT_KEYS and not isinstance(value, str):
        raise TopicMapError(where, f"{name} must be a string, not {_kind(value)}")
    if key == "topic":
        return _topic_name(name, str(value), where)
    if key == "probes":
        if not isinstance(value, list) or not all(isinstance(p, str) for p in value):
            raise TopicMapError(where, f"{name} must be an array of strings, not {_kind(value)}")
        return tuple(value)
    if key == "thruster":
        if isinstance(value, bool) or not isinstance(value, int):
            raise TopicMapError(where, f"{name} must be an integer 1-4, not {_kind(value)}")
        return value
    if key in _NUMBER_KEYS:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise TopicMapError(where, f"{name} must be a finite number, not {_kind(value)}")
        return float(value)
    return value


def _topic_name(name: str, value: str, where: Path) -> str:
    """A topic as the readers name it: a bare DataFlash/MAVLink message name (``ATT``) gets its leading '/'."""
    if not value.strip():
        raise TopicMapError(where, f"{name} must name a topic, not {_kind(value)}")
    return value if value.startswith("/") else "/" + value


def _kind(value: object) -> str:
    """What a TOML value is, for a message: the type and a short text of the value."""
    kinds = {bool: "boolean", int: "integer", float: "float", str: "string", list: "array", dict: "table"}
    kind = kinds.get(type(value), type(value).__name__)
    shown = repr(value) if not isinstance(value, (list, dict)) else f"of {len(value)}"
    return f"the {kind} {shown if len(shown) <= 40 else shown[:37] + '...'}"


def _deepest_key(text: str) -> tuple[str, int]:
    """The key (and its line) whose value opens the most nested brackets: where a too-deep value is.

    A plain scan that skips comments and strings; good enough to point at the
    culprit after tomllib gave up on it.
    """
    key, line, depth, best = "?", 1, 0, ("?", 1, -1)
    i, n, start = 0, len(text), 0
    while i < n:
        c = text[i]
        if c == "\n":
            line, start = line + 1, i + 1
        elif c == "#":
            i = text.find("\n", i) - 1 if "\n" in text[i:] else n
        elif c in "\"'":
            q = c * 3 if text.startswith(c * 3, i) else c
            j = i + len(q)
            while j < n and not text.startswith(q, j):
                j += 2 if c == '"' and text[j] == "\\" else 1
            line += text.count("\n", i, j)
            i = j + len(q) - 1
        elif c in "[{":
            depth += 1
            if depth > best[2]:
                best = (key, line, depth)
        elif c in "]}":
            depth = max(depth - 1, 0)
        elif c == "=" and depth == 0:
            key = text[start:i].strip() or "?"
        i += 1
    return best[0], best[1]


def load_map(path: PathLike) -> TopicMap:
    """Read a TOML topic map file."""
    return parse_map(read_map_text(path), Path(path))


def read_map_text(path: PathLike) -> str:
    """A topic map file's text: a regular file of at most ``MAP_MAX_BYTES`` (a device or FIFO is never opened)."""
    from uuvlab.cliargs import read_text_input
    from uuvlab.errors import InputFileError

    p = Path(path)
    try:
        return read_text_input(p, "topic map", MAP_MAX_BYTES)
    except InputFileError as err:
        raise TopicMapError(p, f"cannot be read: {err.problem}") from None


def default_map() -> TopicMap:
    """The vehicle contract of DESIGN 4."""
    src: list[SignalSource] = [
        SignalSource(
            "ranges", contract.SONAR_TOPICS[p], field="range", probe=p, min_field="min_range", max_field="max_range"
        )
        for p in PROBES
    ]
    src.append(SignalSource("heading", contract.COMPASS_TOPIC, field="heading_deg"))
    src.append(SignalSource("target", contract.TARGET_TOPIC, field="heading_deg"))
    src.append(SignalSource("plan", contract.PLAN_TOPIC))
    src.append(SignalSource("control", contract.CONTROL_TOPIC))
    src.append(SignalSource("thrusters", contract.THRUSTER_TOPIC))
    src.append(SignalSource("ground_truth", contract.GROUND_TRUTH_TOPIC))
    src.append(SignalSource("config", contract.CONFIG_TOPIC))
    return TopicMap(tuple(src))


def with_overrides(base: TopicMap, extra: Iterable[SignalSource]) -> TopicMap:
    """``base`` with every signal named in ``extra`` replaced by ``extra``'s sources."""
    extra = tuple(extra)
    names = {s.signal for s in extra}
    return replace(base, sources=tuple(s for s in base.sources if s.signal not in names) + extra)


def as_map(topic_map: object) -> TopicMap | None:
    """Accept a TopicMap, a TOML file path, or None."""
    if topic_map is None or isinstance(topic_map, TopicMap):
        return topic_map
    if isinstance(topic_map, (str, Path)):
        return load_map(topic_map)
    raise TypeError(f"topic_map must be a TopicMap, a TOML path or None, not {type(topic_map).__name__}")


__all__ = [
    "SignalSource",
    "TopicMap",
    "parse_map",
    "load_map",
    "default_map",
    "as_map",
    "CONVERTERS",
    "SIGNALS",
]
