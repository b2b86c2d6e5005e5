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

This module is knowledge only and reads no file, so the readers (``readers/dataflash.py``,
``readers/tlog.py``) import it from below; what is read from an ArduPilot log beyond its
tables (parameters, firmware, flight events, modes) is ``uuvlab.logs.ardulog``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from uuvlab.onboard import wrap360

from . import contract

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

#: Whether each ArduSub mode has a heading controller engaged, and why (ArduSub's mode_*.cpp). Heading
#: hold is what Table 6 measures: where the autopilot does not hold a heading, its yaw target (ATT.DesYaw)
#: follows the vehicle or the pilot's stick and a deviation from it says nothing (DESIGN 7).
HEADING_HOLD: dict[str, tuple[bool, str]] = {
    "MANUAL": (False, "the pilot's sticks go straight to the motors"),
    "ACRO": (False, "rate control: the yaw target is the integral of the pilot's yaw-rate stick"),
    "SURFACE": (False, "yaw is rate-controlled from the pilot's stick, no heading hold"),
    "MOTOR_DETECT": (False, "motor direction detection: no attitude control"),
    "STABILIZE": (True, "holds the heading whenever the pilot gives no yaw input"),
    "ALT_HOLD": (True, "holds the heading whenever the pilot gives no yaw input"),
    "POSHOLD": (True, "holds the heading whenever the pilot gives no yaw input"),
    "SURFTRAK": (True, "holds the heading whenever the pilot gives no yaw input"),
    "AUTO": (True, "the mission's yaw (towards the next waypoint, or as the mission commands)"),
    "GUIDED": (True, "the yaw the ground station commands"),
    "CIRCLE": (True, "the yaw towards the circle's centre (a moving target)"),
}


def holds_heading(mode: str) -> tuple[bool, str]:
    """Whether ArduSub mode ``mode`` (its name) holds a heading, and why; a mode uuvlab does not know does not."""
    return HEADING_HOLD.get(mode, (False, "a mode uuvlab does not know: its heading control is unknown"))


#: ArduSub's neutral output and half range (MOT_PWM_MIN/MAX defaults 1100/1900 us).
PWM_NEUTRAL_US = 1500.0
PWM_HALF_RANGE_US = 400.0
#: the rangefinders' topics: ``/rangefinder/<instance>``, sensor_msgs/Range in metres
RANGEFINDER_TOPIC = "/rangefinder"
#: motors named T1..T4 in the thrusters table (ArduSub motor numbers 1..4, horizontal on the BlueROV2)
THRUSTER_COUNT = 4


def mode_name(number: float) -> str:
    """The ArduSub name of flight mode ``number`` (``MODE_<n>`` for numbers ArduSub does not define,
    ``MODE_invalid`` for a value that is no mode number: NaN, inf, a fraction; a damaged record
    must not stop the reading, and the scorer takes such a mode as holding no heading)."""
    value = float(number)
    if not math.isfinite(value) or value != int(value):
        return "MODE_invalid"
    return MODES.get(int(value), f"MODE_{int(value)}")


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


#: the units of the thruster values an ArduPilot log holds, by topic (RawLog.units)
THRUST_UNITS_BY_TOPIC: dict[str, str] = {
    "/RCOU": "pwm_us",
    "/SERVO_OUTPUT_RAW": "pwm_us",
    contract.THRUSTER_TOPIC: "normalised",  # derived by pwm_to_command: no thrust curve, no newtons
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
__all__ = [
    "DERIVED",
    "EVENTS",
    "EVENT_SOURCES",
    "HEADING_HOLD",
    "MODES",
    "PARAMETER_SOURCES",
    "Derivation",
    "holds_heading",
    "mode_name",
    "pwm_to_command",
    "thruster_command",
    "THRUST_UNITS_BY_TOPIC",
]
