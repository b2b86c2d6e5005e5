"""The tunnel world: 3-DOF dynamics, sensors, the closed-loop runner and scenarios (DESIGN 5)."""

from .errors import ScenarioError
from .runner import SimRun, simulate
from .scenarios import SCENARIOS, Scenario, get_scenario
from .sensors import CompassModel, SonarModel, sound_speed_mps
from .tunnel import Location, Tunnel
from .vehicle import VehicleParams, VehicleState, rk4_step

__all__ = [
    "CompassModel", "Location", "SCENARIOS", "Scenario", "ScenarioError", "SimRun", "SonarModel", "Tunnel",
    "VehicleParams", "VehicleState", "get_scenario", "rk4_step", "simulate", "sound_speed_mps",
]
