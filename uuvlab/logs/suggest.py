"""``uuvlab inspect --suggest-map``: a complete topic map for a log, with the alternatives commented.

The map is what the guesser would use (``guess.guess_map``): the contract's
topics the log has, and per other signal the best candidate; every other
candidate follows its signal as a commented-out table, ready to swap in, and a
signal nothing fits is a comment saying so. ``parse_map`` reads the text back
as the guessed map (the comments are only comments).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .guess import Candidate, candidates, guess_map
from .topicmap import SIGNALS, SignalSource, TopicMap


def _toml(sources: tuple[SignalSource, ...]) -> list[str]:
    """The TOML tables of some sources (without the map's own header comment)."""
    return [line for line in TopicMap(sources).to_toml().splitlines() if line and not line.startswith("#")]


def _key(s: SignalSource) -> str:
    return f"ranges:{s.probe}" if s.signal == "ranges" and s.probe else s.signal


def suggest_map(topics: Mapping[str, str], where: str = "") -> str:
    """The suggested map for a log with ``topics`` (name -> type) as TOML text."""
    chosen = guess_map(topics)
    cands = candidates(topics)
    lines = [f"# uuvlab topic map suggested for {where}" if where else "# uuvlab topic map (suggested)"]
    lines.append("# the best candidate per signal; the others are commented out below it: swap to use one")
    keys: list[str] = []
    for s in chosen.sources:
        if _key(s) not in keys:
            keys.append(_key(s))
    for key in [k for k in cands if k not in keys]:
        keys.append(key)
    keys.sort(key=lambda k: SIGNALS.index(k.split(":")[0]))
    for key in keys:
        used = tuple(s for s in chosen.sources if _key(s) == key)
        lines.append("")
        if used:
            name = key.replace(":", " ")
            # why this one: the guess's own line (ground truth standing in, errors passed over, the unit)
            lines += [f"# guessed: {g}" for g in chosen.guessed if g.startswith(name + ":")]
            lines += _toml(used)
        else:
            name = key.replace(":", " ")
            told = next((m for m in chosen.missing if m.startswith(name + ":")), None)
            lines.append(f"# {told}" if told else f"# {name}: no topic fits")
        lines += _alternatives(cands.get(key, []), {s.topic for s in used})
    return "\n".join(lines) + "\n"


def _alternatives(sets: list[list[Candidate]], taken: set[str]) -> list[str]:
    out: list[str] = []
    for cs in sets:
        if {c.source.topic for c in cs} <= taken:
            continue
        out.append(f"# alternative: {', '.join(c.source.topic for c in cs)} ({cs[0].why})")
        out += ["# " + line for line in _toml(tuple(c.source for c in cs))]
    return out


_NUMERIC = {"float32", "float64", "int8", "int16", "int32", "int64", "uint8", "uint16", "uint32", "uint64"}
_QUAT = "geometry_msgs/msg/Quaternion"
#: the field for a type unknown to the typestore (a custom type): its usual value field
_FALLBACK = ("data", "heading_deg", "yaw", "heading")


def field_paths(msgtype: str, limit: int = 60) -> list[str]:
    """The field paths of ``msgtype`` that can hold a heading: numbers, quaternions, first array elements.

    From uuvlab's ROS 2 typestore (the common ROS types and uuv_msgs); a type it
    does not know gives the usual value fields (``data`` first), to be checked on reading.
    """
    from .types import typestore

    store = typestore("ros2")
    name = msgtype if "/msg/" in msgtype else msgtype.replace("/", "/msg/", 1)
    if name not in store.fielddefs:
        return list(_FALLBACK)
    out: list[str] = []
    _walk(store.fielddefs, name, "", out, 0, limit)
    return sorted(out, key=lambda f: not f.endswith("orientation"))  # a heading is most often a quaternion


def _walk(defs: Any, name: str, prefix: str, out: list[str], depth: int, limit: int) -> None:
    if depth > 4 or len(out) >= limit:
        return
    for field, (node, desc) in defs[name][1]:
        path = prefix + field
        kind = getattr(node, "name", str(node))
        if kind == "BASE" and desc[0] in _NUMERIC:
            out.append(path)
        elif kind == "NAME" and desc == _QUAT:
            out.append(path)
        elif kind == "NAME" and desc in defs and not desc.endswith(("/Header", "/Time")):
            _walk(defs, desc, path + ".", out, depth + 1, limit)
        elif kind in ("ARRAY", "SEQUENCE") and getattr(desc[0][0], "name", "") == "BASE" and desc[0][1][0] in _NUMERIC:
            out.append(path + "[0]")


def convert_for(msgtype: str, field: str) -> str:
    """The converter a field of a type most likely needs: quaternions to compass, radians named so, else none."""
    if field.endswith("orientation"):
        return "enu_quat_to_heading"
    if msgtype.endswith("MagneticField"):
        return "magnetic_field_to_heading"
    return "none"
