"""The units a thruster signal can be in, and how each is said (issue 23: units follow the data).

uuvlab's own vehicle records thrusts in newtons (DESIGN 3.3). Other vehicles
record commands: ArduSub's motor outputs as PWM pulse widths (``RCOU.C1..``,
``SERVO_OUTPUT_RAW.servo1_raw..``), which its reader also gives as normalised
commands in [-1, 1] on ``/thrusters/command``; a Gazebo thruster plugin takes
normalised inputs too. The thrusters table's columns keep their names
(``t1_n`` .. ``t4_n``, from the contract); what the numbers are is
``LogMeta.thrust_unit`` (``MissionLog.thrust_unit``), one of ``THRUST_UNITS``,
and every axis, table and report says it with ``thrust_label``.
"""

from __future__ import annotations

#: the unit of uuvlab's own thrust commands: what the allocator and a what-if in newtons need
NEWTONS = "N"
#: unit -> the axis label of the thrusters table's values
THRUST_UNITS: dict[str, str] = {
    NEWTONS: "thrust (N)",
    "normalised": "thrust command (normalised, -1..1)",
    "pwm_us": "thrust command (PWM, µs)",
    "unknown": "thrust command (unit unknown)",
}
#: unit -> the short form a table cell or a column header takes
THRUST_SHORT: dict[str, str] = {NEWTONS: "N", "normalised": "normalised", "pwm_us": "µs", "unknown": "unit unknown"}


def thrust_label(unit: str) -> str:
    """The axis label of thrusts in ``unit`` (``thrust (N)``, ``thrust command (PWM, µs)``, ...)."""
    return THRUST_UNITS.get(unit, THRUST_UNITS["unknown"])


def thrust_short(unit: str) -> str:
    """The unit as a table says it after a number (``N``, ``µs``, ``normalised``)."""
    return THRUST_SHORT.get(unit, THRUST_SHORT["unknown"])


__all__ = ["NEWTONS", "THRUST_SHORT", "THRUST_UNITS", "thrust_label", "thrust_short"]
