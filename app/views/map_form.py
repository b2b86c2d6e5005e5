"""The Logs page's topic-map form: per signal, topic and field dropdowns of what the log holds (issue 14).

Heading and target take a topic, a field, a converter and a stamp; each tunnel
probe a topic and field (the limits from the type's own fields); the
thrusters one topic per thruster, one array topic, or a uuv_msgs
ThrusterCommand topic, and their unit (N, normalised, pwm_us, unknown). The
form starts from the map the log was read with, and saving it keeps the
signals it does not show (plan, control, ground truth, config). Saved through
the same path as the TOML editor (logs._save_map).
"""

from __future__ import annotations

import os
import re
from dataclasses import replace
from typing import TYPE_CHECKING

import streamlit as st

from uuvlab.errors import UuvlabError
from uuvlab.logs.suggest import convert_for, field_paths
from uuvlab.logs.topicmap import CONVERTERS, STAMPS, VALUE_SIGNALS, SignalSource, TopicMap
from uuvlab.logs.units import THRUST_UNITS
from uuvlab.onboard import PROBES

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog
    from uuvlab.workspace import LogEntry

#: the signals the form shows (and so replaces when saved)
FORM_SIGNALS = (*VALUE_SIGNALS, "ranges", "thrusters")
NONE = "(not mapped)"
PER_THRUSTER, ARRAY, COMMAND = "one topic per thruster", "one array topic", "a uuv_msgs ThrusterCommand topic"
THRUSTER_MODES = (NONE, PER_THRUSTER, ARRAY, COMMAND)
#: a probe's limits, from the fields its type carries
_LIMITS = {"sensor_msgs/msg/Range": ("min_range", "max_range"), "sensor_msgs/msg/LaserScan": ("range_min", "range_max")}


def _ros2(msgtype: str) -> str:
    return msgtype if "/msg/" in msgtype else msgtype.replace("/", "/msg/", 1)


def stamp_for(msgtype: str) -> str:
    """``header`` for a type that carries one (stamped ROS types, ArduPilot's raw topics), else ``log_time``."""
    from uuvlab.logs.types import typestore

    defs = typestore("ros2").fielddefs.get(_ros2(msgtype))
    if defs is not None:
        return "header" if any(name == "header" for name, _ in defs[1]) else "log_time"
    return "header" if msgtype.endswith("Stamped") or msgtype.startswith("ardupilot/") else "log_time"


#: topic -> its field paths (what the field dropdowns offer)
Paths = dict[str, list[str]]
_NUMERIC = frozenset("bool byte char float32 float64 int8 int16 int32 int64 uint8 uint16 uint32 uint64".split())


def msgdef_fields(msgdef: str) -> list[str]:
    """The top-level numeric and quaternion fields of a ``.msg`` definition (first array elements as ``[0]``)."""
    out: list[str] = []
    for line in re.split(r"^=+$", msgdef, maxsplit=1, flags=re.M)[0].splitlines():
        words = line.split("#", 1)[0].split()
        if len(words) != 2 or "=" in line:  # blank, comment or constant
            continue
        typ, name = words
        base = typ.split("[", 1)[0]
        if base in _NUMERIC:
            out.append(name + "[0]" if "[" in typ else name)
        elif base.endswith("Quaternion"):
            out.append(name)
    return out


@st.cache_data(show_spinner=False, max_entries=32)
def _embedded(path: str, size: int, mtime_ns: int) -> dict[str, list[str]]:
    """Per message type, the fields its definition in the log gives (``size``/``mtime_ns``: the cache key)."""
    from uuvlab.logs import open_raw

    try:
        with open_raw(path) as raw:
            conns = raw.connections.values()
            return {c.msgtype: msgdef_fields(c.msgdef) for c in conns if c.msgdef_format == "msg"}
    except (UuvlabError, OSError):  # the log was read a moment ago; without its definitions: the usual names
        return {}


def topic_fields(path: str, types: dict[str, str]) -> Paths:
    """Per topic, its field paths: from the typestore, else from the definition the log carries.

    A type the typestore does not know (ArduPilot's raw topics, a simulator
    plugin's message) is looked up in the log's own definitions, read once per file.
    """
    from uuvlab.logs.types import typestore

    known = typestore("ros2").fielddefs
    embedded: dict[str, list[str]] = {}
    if any(_ros2(m) not in known for m in types.values()):
        try:
            info = os.stat(path)
            embedded = _embedded(path, info.st_size, info.st_mtime_ns)
        except OSError:
            embedded = {}
    return {t: (embedded.get(m) if _ros2(m) not in known else None) or field_paths(m) for t, m in types.items()}


def _pick(label: str, options: list[str], current: str | None, key: str, where: object = st) -> str:
    """A selectbox starting at ``current`` (the first option when it is not one)."""
    index = options.index(current) if current in options else 0
    return str(where.selectbox(label, options, index=index, key=key))  # type: ignore[attr-defined]


def _fields(fields: list[str], current: str, prefer: tuple[str, ...]) -> list[str]:
    """A topic's field paths, the current one and the preferred ones first."""
    first = [f for f in (current, *prefer) if f and (f in fields or f == current)]
    return list(dict.fromkeys(first + fields))


def _value_ui(signal: str, sha: str, sm: TopicMap, types: dict[str, str], paths: Paths) -> list[SignalSource]:
    """Heading or target: topic, field, converter and stamp."""
    cur = next(iter(sm.for_signal(signal)), None)
    st.markdown(f"**{signal}**")
    topic = _pick("topic", [NONE, *types], cur.topic if cur else None, f"form_{signal}_topic_{sha}")
    if topic == NONE:
        return []
    same = cur if cur is not None and cur.topic == topic else None
    fields = _fields(paths[topic], same.field if same else "", ())
    field = _pick("field", fields, same.field if same else None, f"form_{signal}_field_{sha}_{topic}")
    conv = same.convert if same and same.field == field else convert_for(types[topic], field)
    c1, c2 = st.columns(2)
    convert = _pick("convert", list(CONVERTERS), conv, f"form_{signal}_conv_{sha}_{topic}", c1)
    stamp0 = same.stamp if same else stamp_for(types[topic])
    stamp = _pick("stamp", list(STAMPS), stamp0, f"form_{signal}_stamp_{sha}_{topic}", c2)
    return [SignalSource(signal, topic, field=field, convert=convert, stamp=stamp)]


def _array_fields(fields: list[str], current: str) -> list[str]:
    """A topic's array fields (``data`` of a MultiArray), the current one first."""
    arrays = [f.removesuffix("[0]") for f in fields if f.endswith("[0]")]
    return list(dict.fromkeys([f for f in (current,) if f] + (arrays or ["data"])))


def _row(
    label: str,
    key: str,
    cur: SignalSource | None,
    types: dict[str, str],
    paths: Paths,
    prefer: tuple[str, ...],
    array: bool = False,
) -> tuple[str, str, str, SignalSource | None] | None:
    """One topic / field / stamp row; (topic, field, stamp, the current source if on that topic) or None.

    ``array``: the field is a whole array (one topic for all thrusters), not one number.
    """
    c = st.columns(3)
    topic = _pick(label, [NONE, *types], cur.topic if cur else None, f"{key}_topic", c[0])
    if topic == NONE:
        return None
    same = cur if cur is not None and cur.topic == topic else None
    now = same.field if same else ""
    fields = _array_fields(paths[topic], now) if array else _fields(paths[topic], now, prefer)
    field = _pick("field", fields, None, f"{key}_field_{topic}", c[1])
    stamp = _pick("stamp", list(STAMPS), same.stamp if same else stamp_for(types[topic]), f"{key}_stamp_{topic}", c[2])
    return topic, field, stamp, same


def _ranges_ui(sha: str, sm: TopicMap, types: dict[str, str], paths: Paths) -> list[SignalSource]:
    """One row per tunnel probe; a map reading all probes from one array topic is kept as it is."""
    st.markdown("**ranges** (one topic per probe)")
    cur = sm.for_signal("ranges")
    if any(s.probes for s in cur):
        st.caption("This map reads the probes from one array topic: edit it in the TOML editor (kept as it is).")
        return list(cur)
    out: list[SignalSource] = []
    for probe in PROBES:
        now = next((s for s in cur if s.probe == probe), None)
        row = _row(probe, f"form_range_{probe}_{sha}", now, types, paths, ("range", "ranges[0]", "data"))
        if row is None:
            continue
        topic, field, stamp, same = row
        lo, hi = _LIMITS.get(_ros2(types[topic]), ("", ""))
        if same is not None and (same.min_field, same.max_field) != ("", ""):
            lo, hi = same.min_field, same.max_field
        src = SignalSource("ranges", topic, field=field, stamp=stamp, probe=probe, min_field=lo, max_field=hi)
        if same is not None:  # the constant limits a map gave this probe
            src = replace(src, min_range_m=same.min_range_m, max_range_m=same.max_range_m)
        out.append(src)
    return out


def _thruster_mode(cur: tuple[SignalSource, ...]) -> str:
    if not cur:
        return NONE
    if any(s.thruster for s in cur):
        return PER_THRUSTER
    return ARRAY if cur[0].field else COMMAND


def _thrusters_ui(sha: str, sm: TopicMap, types: dict[str, str], paths: Paths) -> list[SignalSource]:
    """Thruster commands: one topic per thruster (t1..t4), one array topic, or a ThrusterCommand topic."""
    st.markdown("**thrusters**")
    cur = sm.for_signal("thrusters")
    mode = _pick("thrusters from", list(THRUSTER_MODES), _thruster_mode(cur), f"form_thrusters_mode_{sha}")
    if mode == PER_THRUSTER:
        out = []
        for k in range(1, 5):
            now = next((s for s in cur if s.thruster == k), None)
            row = _row(f"t{k}", f"form_thruster{k}_{sha}", now, types, paths, ("data",))
            if row is not None:
                out.append(SignalSource("thrusters", row[0], field=row[1], stamp=row[2], thruster=k))
        return out
    if mode == ARRAY:
        now = next((s for s in cur if not s.thruster and s.field), None)
        row = _row("array topic", f"form_thrusters_{sha}", now, types, paths, (), array=True)
        return [] if row is None else [SignalSource("thrusters", row[0], field=row[1], stamp=row[2])]
    if mode == COMMAND:
        now = next((s for s in cur if not s.field), None)
        commands = [t for t, m in types.items() if m.endswith("ThrusterCommand")] or list(types)
        topic = _pick("topic", commands, now.topic if now else None, f"form_thrusters_command_{sha}")
        return [SignalSource("thrusters", topic)]
    return []


def _with_unit(thrusters: list[SignalSource], sha: str, read_as: str) -> list[SignalSource]:
    """The thruster sources with the unit picked (issue 23): what their numbers are, as read by default."""
    if not thrusters:
        return thrusters
    unit = _pick("thruster unit", list(THRUST_UNITS), read_as, f"form_thrusters_unit_{sha}")
    return [replace(s, unit=unit) for s in thrusters]


def map_form_ui(entry: LogEntry, log: MissionLog) -> str | None:
    """The form for one log; the map's TOML when the user saves it (the signals it does not show kept)."""
    sha, sm = entry.sha256, log.signal_map
    types = {t.name: t.msgtype for t in log.meta.topics}
    paths = topic_fields(log.meta.path, types)
    chosen: list[SignalSource] = []
    for signal in VALUE_SIGNALS:
        chosen += _value_ui(signal, sha, sm, types, paths)
    chosen += _ranges_ui(sha, sm, types, paths)
    chosen += _with_unit(_thrusters_ui(sha, sm, types, paths), sha, log.thrust_unit)
    if not st.button("Save the form's map and re-read", key=f"form_save_{sha}"):
        return None
    rest = tuple(s for s in sm.sources if s.signal not in FORM_SIGNALS)
    return TopicMap(tuple(chosen) + rest).to_toml()
