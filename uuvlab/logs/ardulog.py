"""What an ArduPilot log (DataFlash ``.BIN``, MAVLink ``.tlog``) records beyond its tables, read from the file.

Its parameters and firmware banner (``read_settings``, ``read_parameters``: what ``uuvlab diff``
compares), its flight events (``flight_events``: modes, arming, events, text messages) and the
mode changes on a MissionLog's axis (``modes_table``: ``MissionLog.modes`` of a log ``open_log``
read). Each is one more pass over the file through the raw readers and decoders, so a damaged
file fails (or is salvaged) as it does for ``open_log``; the knowledge it reads by (modes,
event ids, the parameter messages) is ``uuvlab.logs.ardusub``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from uuvlab.errors import UuvlabError

from .ardusub import DERIVED, EVENT_SOURCES, EVENTS, PARAMETER_SOURCES, mode_name
from .ingest.decode import Decoders
from .model import empty_modes
from .readers.registry import open_raw

if TYPE_CHECKING:
    from .model import MissionLog

_MAV_AUTOPILOT_INVALID = 8  # a ground station's own heartbeat
_ARMED_BIT = 128  # MAV_MODE_FLAG_SAFETY_ARMED


def _messages(path: str | Path, topics: tuple[str, ...]) -> Iterator[tuple[str, int, Any]]:
    """(topic, stamp_ns, decoded message) of an ArduPilot log's ``topics``, in file order; nothing for other logs.

    Read through the log layer's raw reader and decoders, so a damaged file
    fails (or is salvaged) as it is for ``open_log``.
    """
    decoders = Decoders()
    with open_raw(path) as raw:
        if raw.format not in DERIVED:
            return
        want = {cid: c.topic for cid, c in raw.connections.items() if c.topic in topics}
        decode = {cid: decoders.make(raw.connections[cid])[0] for cid in want}
        for cid, _, data in raw.iterate():
            des = decode.get(cid)
            if des is not None:
                msg: Any = des(data)
                st = msg.header.stamp
                yield want[cid], st.sec * 1_000_000_000 + st.nanosec, msg


def read_parameters(path: str | Path) -> dict[str, float]:
    """An ArduPilot log's parameters (``PARM`` / ``PARAM_VALUE``), the last value of each, sorted by name.

    Any other log gives ``{}``.
    """
    params, _ = read_settings(path)
    return params


#: the firmware's banner among a log's text messages ("ArduSub V4.1.0 (89639005)")
_FIRMWARE = ("ArduSub ", "ArduCopter ", "ArduPlane ", "ArduRover ", "APM:")


def read_settings(path: str | Path) -> tuple[dict[str, float], str | None]:
    """An ArduPilot log's parameters (as ``read_parameters``) and its firmware banner (None: not logged).

    One pass over the file; any other log gives ``({}, None)``.
    """
    out: dict[str, float] = {}
    firmware: str | None = None
    for topic, _, msg in _messages(path, (*PARAMETER_SOURCES, "/MSG", "/STATUSTEXT")):
        if topic in PARAMETER_SOURCES:
            name, value = PARAMETER_SOURCES[topic]
            # a damaged format (two FMTs named PARM, its fields swapped) leaves a record without a
            # text name or a number value: that record names no parameter, the rest still do
            key, number = getattr(msg, name, None), getattr(msg, value, None)
            if isinstance(key, str) and isinstance(number, int | float) and key:
                out[key] = float(number)
        elif firmware is None:
            text = str(getattr(msg, "Message" if topic == "/MSG" else "text", ""))
            firmware = text if text.startswith(_FIRMWARE) else None
    return dict(sorted(out.items())), firmware


def _whole(value: object) -> int | None:
    """A logged code (mode number, event id) as an int; None when it is no number (NaN, inf: damage)."""
    try:
        v = float(value)  # type: ignore[arg-type]  # arg-type: decoded fields are numbers or damage
    except (TypeError, ValueError):
        return None
    return int(v) if math.isfinite(v) else None


def _event(topic: str, msg: Any, last: dict[str, float]) -> tuple[str, float, str] | None:
    """(kind, code, text) of one message, or None (a heartbeat that changes nothing, a GCS's heartbeat)."""
    if topic == "/MODE":
        return "mode", msg.ModeNum, f"{mode_name(msg.ModeNum)} (reason {_whole(msg.Rsn)})"
    if topic == "/EV":
        ev = _whole(msg.Id)
        return "event", msg.Id, EVENTS.get(ev, f"event {ev}") if ev is not None else "event ?"
    if topic == "/ARM":
        return "arm", msg.ArmState, "armed" if msg.ArmState else "disarmed"
    if topic in ("/MSG", "/STATUSTEXT"):
        return "message", math.nan, str(msg.Message if topic == "/MSG" else msg.text)
    if msg.autopilot == _MAV_AUTOPILOT_INVALID:
        return None
    armed = float((_whole(msg.base_mode) or 0) & _ARMED_BIT)
    if last.get("mode") != msg.custom_mode:
        last["mode"], last["armed"] = msg.custom_mode, armed
        return "mode", msg.custom_mode, mode_name(msg.custom_mode)
    if last.get("armed") != armed:
        last["armed"] = armed
        return "arm", float(armed > 0), "armed" if armed else "disarmed"
    return None


def flight_events(path: str | Path, start_ns: int | None = None) -> pd.DataFrame:
    """The flight modes, arming, events and text messages of an ArduPilot log, one row each.

    Columns ``t_s`` (from ``start_ns``, default the first event; pass the
    MissionLog's ``meta.start_ns`` to share its axis), ``stamp_ns``, ``kind``
    (mode / arm / event / message), ``code`` (mode number, event id, arm
    state; NaN for messages) and ``text``. Other logs give an empty table.
    """
    rows: list[tuple[int, str, float, str]] = []
    last: dict[str, float] = {}
    for topic, st, msg in _messages(path, EVENT_SOURCES):
        ev = _event(topic, msg, last)
        if ev is not None:
            rows.append((st, ev[0], float(ev[1]), ev[2]))
    df = pd.DataFrame(rows, columns=["stamp_ns", "kind", "code", "text"]).astype(
        {"stamp_ns": "int64", "kind": "str", "code": "float64", "text": "str"}
    )
    t0 = start_ns if start_ns is not None else (int(df.stamp_ns.min()) if len(df) else 0)
    df.insert(0, "t_s", (df.stamp_ns - t0) / 1e9)
    return df


def modes_table(log: MissionLog) -> pd.DataFrame:
    """The flight-mode changes of an ArduPilot MissionLog on its time axis; an empty table for other logs.

    Columns ``t_s``, ``stamp_ns``, ``mode`` (ArduSub's name), ``code`` (the
    mode number). A log file no longer readable where ``meta.path`` says
    gives the empty table: the modes are an addition, never a reason to fail.
    """
    empty = empty_modes()
    if log.meta.format not in DERIVED:
        return empty
    try:
        ev = flight_events(log.meta.path, start_ns=log.meta.start_ns)
    except (UuvlabError, OSError):
        return empty
    ev = ev[ev.kind == "mode"].reset_index(drop=True)
    modes = [mode_name(c) for c in ev.code]
    return pd.DataFrame(
        {"t_s": ev.t_s, "stamp_ns": ev.stamp_ns, "mode": pd.Series(modes, dtype="str"), "code": ev.code}
    )


__all__ = ["flight_events", "modes_table", "read_parameters", "read_settings"]
