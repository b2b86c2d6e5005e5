"""The tunnel world: 3-DOF dynamics, sensors, the closed-loop runner and scenarios (DESIGN 5).

Names are imported on first use, so the ``simulate`` verb's registrar (and
``uuvlab --help``) does not import numpy.
"""

from __future__ import annotations

from uuvlab.lazy import lazy_exports

_NAMES = {
    "ScenarioError": "errors",
    "SimRun": "runner",
    "simulate": "runner",
    "SCENARIOS": "scenarios",
    "Scenario": "scenarios",
    "get_scenario": "scenarios",
    "CompassModel": "sensors",
    "SonarModel": "sensors",
    "sound_speed_mps": "sensors",
    "Location": "tunnel",
    "Tunnel": "tunnel",
    "VehicleParams": "vehicle",
    "VehicleState": "vehicle",
    "rk4_step": "vehicle",
}
__all__ = sorted(_NAMES)
__getattr__ = lazy_exports(__name__, _NAMES, globals())
