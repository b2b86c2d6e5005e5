"""ArduSub knowledge: its flight modes, PWM normalisation, and the built-in map onto the vehicle contract.

An ArduSub DataFlash (``.BIN``) or MAVLink telemetry (``.tlog``) log is read as
one topic per message type (``/ATT``, ``/RCOU``, ``/ATTITUDE``, ...; fields as
the log names them, in the units pymavlink gives). On top of those, the
readers derive the contract topics (DESIGN 4) the rest of uuvlab reads, as
``DERIVED`` says:

- ``/compass/heading`` from ``ATT.Yaw`` (DataFlash, degrees, NED: already a
  compass heading) or ``ATTITUDE.yaw`` (tlog, radians in [-pi, pi], NED);
- ``/heading/target`` from ``ATT.DesYaw`` (the attitude controller's yaw
  target) or ``NAV_CONTROLLER_OUTPUT.nav_bearing`` (ArduSub sends its attitude
  target's yaw there, whole degrees);
- ``/thrusters/command`` from ``RCOU.C1..C4`` / ``SERVO_OUTPUT_RAW.servo1..4_raw``:
  ArduSub's motors 1..4 (the horizontal ones on the BlueROV2 frames) as
  normalised commands in [-1, 1] (``pwm_to_command``), *not* newtons: the log
  records no thrust. The raw PWM stays on ``/RCOU`` / ``/SERVO_OUTPUT_RAW``;
- ``/rangefinder/<instance>`` (sensor_msgs/Range, metres) from ``RFND.Dist`` /
  ``DISTANCE_SENSOR.current_distance``: not taken as tunnel probes by default
  (an ArduSub rangefinder usually looks down); a map assigns them.

A user's topic map can name the raw topics like any ROS topic
(``topic = "/ATT"``, ``field = "DesYaw"``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uuvlab.onboard import wrap360

from . import contract

if TYPE_CHECKING:
    import pandas as pd

    from .model import MissionLog

#: ArduSub's flight modes by number (``MODE.ModeNum``, ``HEARTBEAT.custom_mode``; ArduSub/mode.h).
MODES: dict[int, str] = {
    0: "STABILIZE",
    1: "ACRO",
    2: "ALT_HOLD",
    3: "AUTO",
    4: "GUIDED",
    7: "CIRCLE",
    9: "SURFACE",
    16: "POSHOLD",
    19: "MANUAL",
    20: "MOTOR_DETECT",
    21: "SURFTRAK",
}

#: ArduSub's neutral output and half range (MOT_PWM_MIN/MAX defaults 1100/1900 us).
PWM_NEUTRAL_US = 1500.0
PWM_HALF_RANGE_US = 400.0
#: the rangefinders' topics: ``/rangefinder/<instance>``, sensor_msgs/Range in metres
RANGEFINDER_TOPIC = "/rangefinder"
#: motors named T1..T4 in the thrusters table (ArduSub motor numbers 1..4, horizontal on the BlueROV2)
THRUSTER_COUNT = 4


def mode_name(number: int) -> str:
    """The ArduSub name of flight mode ``number`` (``MODE_<n>`` for numbers ArduSub does not define)."""
    return MODES.get(int(number), f"MODE_{int(number)}")


def pwm_to_command(pwm_us: float) -> float:
    """A motor's PWM (us) as a command in [-1, 1] around 1500 us; 0 us (output off) or NaN gives NaN."""
    if not pwm_us > 0:  # also catches NaN
        return math.nan
    return max(-1.0, min(1.0, (float(pwm_us) - PWM_NEUTRAL_US) / PWM_HALF_RANGE_US))


def _degrees(v: float) -> float:
    return wrap360(float(v))


def _radians(v: float) -> float:
    return wrap360(math.degrees(float(v)))


@dataclass(frozen=True)
class Derivation:
    """One contract topic made from fields of one ArduPilot message type.

    ``kind``: ``heading`` (one value through ``convert`` -> a uuv_msgs/Heading)
    or ``thrusters`` (PWM fields -> a uuv_msgs/ThrusterCommand of commands).
    """

    source: str
    topic: str
    fields: tuple[str, ...]
    kind: str
    convert: Callable[[float], float] = float
    #: tlog only: the MAVLink component the message must come from (1: the autopilot), 0: any
    component: int = 0
    #: ``range``: the field telling the sensors apart (one topic ``<topic>/<instance>`` each), and the
    #: factor to metres of the distance fields (distance, then min and max where the message has them)
    instance: str = ""
    scale: float = 1.0


DERIVED: dict[str, tuple[Derivation, ...]] = {
    "dataflash": (
        Derivation("ATT", contract.COMPASS_TOPIC, ("Yaw",), "heading", _degrees),
        Derivation("ATT", contract.TARGET_TOPIC, ("DesYaw",), "heading", _degrees),
        Derivation("RCOU", contract.THRUSTER_TOPIC, tuple(f"C{k + 1}" for k in range(THRUSTER_COUNT)), "thrusters"),
        Derivation("RFND", RANGEFINDER_TOPIC, ("Dist",), "range", instance="Instance"),
    ),
    "tlog": (
        Derivation("ATTITUDE", contract.COMPASS_TOPIC, ("yaw",), "heading", _radians, component=1),
        Derivation("NAV_CONTROLLER_OUTPUT", contract.TARGET_TOPIC, ("nav_bearing",), "heading", _degrees, component=1),
        Derivation(
            "SERVO_OUTPUT_RAW",
            contract.THRUSTER_TOPIC,
            tuple(f"servo{k + 1}_raw" for k in range(THRUSTER_COUNT)),
            "thrusters",
            component=1,
        ),
        Derivation(
            "DISTANCE_SENSOR",
            RANGEFINDER_TOPIC,
            ("current_distance", "min_distance", "max_distance"),
            "range",
            component=1,
            instance="id",
            scale=0.01,  # centimetres
        ),
    ),
}


def thruster_command(pwm_us: tuple[float, ...]) -> tuple[tuple[float, ...], bool]:
    """The normalised commands of the motors' PWM and whether any is at its end stop."""
    cmds = tuple(pwm_to_command(p) for p in pwm_us)
    return cmds, any(abs(c) >= 1.0 for c in cmds if not math.isnan(c))


#: the message types holding parameters, and their name and value fields
PARAMETER_SOURCES: dict[str, tuple[str, str]] = {
    "/PARM": ("Name", "Value"),
    "/PARAM_VALUE": ("param_id", "param_value"),
}
#: the message types the flight-event table is made of
EVENT_SOURCES = ("/MODE", "/EV", "/ARM", "/MSG", "/HEARTBEAT", "/STATUSTEXT")
#: ArduPilot's logged event ids (AP_Logger LogEvent) a sub reports
EVENTS: dict[int, str] = {
    10: "ARMED",
    11: "DISARMED",
    15: "AUTO_ARMED",
    18: "LAND_COMPLETE",
    25: "SET_HOME",
    163: "SURFACED",
    164: "NOT_SURFACED",
    165: "BOTTOMED",
    166: "NOT_BOTTOMED",
}
_MAV_AUTOPILOT_INVALID = 8  # a ground station's own heartbeat
_ARMED_BIT = 128  # MAV_MODE_FLAG_SAFETY_ARMED


def _messages(path: str | Path, topics: tuple[str, ...]) -> Iterator[tuple[str, int, Any]]:
    """(topic, stamp_ns, decoded message) of an ArduPilot log's ``topics``, in file order; nothing for other logs.

    Read through the log layer's raw reader and decoders, so a damaged file
    fails (or is salvaged) as it is for ``open_log``.
    """
    from .ingest.decode import Decoders
    from .open import open_raw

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
            out[str(getattr(msg, name))] = float(getattr(msg, value))
        elif firmware is None:
            text = str(msg.Message if topic == "/MSG" else msg.text)
            firmware = text if text.startswith(_FIRMWARE) else None
    return dict(sorted(out.items())), firmware


def _event(topic: str, msg: Any, last: dict[str, float]) -> tuple[str, float, str] | None:
    """(kind, code, text) of one message, or None (a heartbeat that changes nothing, a GCS's heartbeat)."""
    if topic == "/MODE":
        return "mode", msg.ModeNum, f"{mode_name(int(msg.ModeNum))} (reason {int(msg.Rsn)})"
    if topic == "/EV":
        return "event", msg.Id, EVENTS.get(int(msg.Id), f"event {int(msg.Id)}")
    if topic == "/ARM":
        return "arm", msg.ArmState, "armed" if msg.ArmState else "disarmed"
    if topic in ("/MSG", "/STATUSTEXT"):
        return "message", math.nan, str(msg.Message if topic == "/MSG" else msg.text)
    if msg.autopilot == _MAV_AUTOPILOT_INVALID:
        return None
    armed = float(int(msg.base_mode) & _ARMED_BIT)
    if last.get("mode") != msg.custom_mode:
        last["mode"], last["armed"] = msg.custom_mode, armed
        return "mode", msg.custom_mode, mode_name(int(msg.custom_mode))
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
    import pandas as pd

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
    import pandas as pd

    from uuvlab.errors import UuvlabError

    empty = pd.DataFrame({"t_s": [], "stamp_ns": [], "mode": [], "code": []}).astype(
        {"t_s": "float64", "stamp_ns": "int64", "mode": "str", "code": "float64"}
    )
    if log.meta.format not in DERIVED:
        return empty
    try:
        ev = flight_events(log.meta.path, start_ns=log.meta.start_ns)
    except (UuvlabError, OSError):
        return empty
    ev = ev[ev.kind == "mode"].reset_index(drop=True)
    modes = [mode_name(int(c)) for c in ev.code]
    return pd.DataFrame(
        {"t_s": ev.t_s, "stamp_ns": ev.stamp_ns, "mode": pd.Series(modes, dtype="str"), "code": ev.code}
    )


__all__ = [
    "modes_table",
    "MODES",
    "DERIVED",
    "Derivation",
    "flight_events",
    "mode_name",
    "pwm_to_command",
    "read_parameters",
    "read_settings",
    "thruster_command",
]
