"""The tunnel world: 3-DOF dynamics, sensors, the closed-loop runner and scenarios (DESIGN 5).

Names are imported on first use, so the ``simulate`` verb's registrar (and
``uuvlab --help``) does not import numpy.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from uuvlab.lazy import lazy_exports

if TYPE_CHECKING:  # every name of _EXPORTS, for type checkers; at run time each is imported on first use
    from .errors import ScenarioError as ScenarioError
    from .runner import SimRun as SimRun
    from .runner import simulate as simulate
    from .scenarios import SCENARIOS as SCENARIOS
    from .scenarios import Scenario as Scenario
    from .scenarios import get_scenario as get_scenario
    from .sensors import CompassModel as CompassModel
    from .sensors import SonarModel as SonarModel
    from .sensors import sound_speed_mps as sound_speed_mps
    from .tunnel import Location as Location
    from .tunnel import Tunnel as Tunnel
    from .vehicle import VehicleParams as VehicleParams
    from .vehicle import VehicleState as VehicleState
    from .vehicle import rk4_step as rk4_step

_EXPORTS = {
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
__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS, globals())
