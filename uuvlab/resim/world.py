"""The world a log is re-simulated in: its recorded scenario, or one reconstructed from its data.

``world="scenario"`` rebuilds the simulator's world exactly from the ``scenario`` entry of
the log's /uuvlab/config (tunnel, vehicle, water, sensors, timing, seed), as
``uuvlab.sim`` writes it. ``world="log"`` asks ``uuvlab.resim.reconstruct`` for a world
built from the log's own data, with the yaw model ``uuvlab.resim.identify`` fits.
``"auto"`` is the first when the log records a scenario, else the second.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

from uuvlab.sim.errors import ScenarioError
from uuvlab.sim.scenarios import Scenario

from .errors import ResimError, UnusableLogError

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog

WorldKind = Literal["auto", "scenario", "log"]
WORLDS: tuple[str, ...] = ("auto", "scenario", "log")


@dataclass(frozen=True)
class World:
    """The world used: ``kind`` ("scenario" or "log"), the simulator scenario, notes, the model.

    ``model`` is the identified yaw model (``uuvlab.resim.identify.YawModel``) for a
    reconstructed world, None for a recorded scenario (whose parameters are known exactly).
    """

    kind: str
    scenario: Scenario
    notes: tuple[str, ...] = ()
    model: Any = None
    details: dict[str, Any] = field(default_factory=dict)

    def describe(self) -> str:
        """One line for people: which world, and what was assumed."""
        if self.kind == "scenario":
            head = f"recorded scenario {self.scenario.name!r} (seed {self.scenario.seed})"
        else:
            head = "reconstructed from the log's data"
        return head + ("; " + "; ".join(self.notes) if self.notes else "")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: kind, description, notes and the scenario used."""
        return {
            "kind": self.kind,
            "description": self.describe(),
            "notes": list(self.notes),
            "scenario": self.scenario.to_dict(),
            **self.details,
        }


def recorded_scenario(log: MissionLog) -> dict[str, Any] | None:
    """The ``scenario`` entry of the log's /uuvlab/config, or None when it has none."""
    if not log.config_json:
        return None
    try:
        doc = json.loads(log.config_json)
    except ValueError:
        return None
    scenario = doc.get("scenario") if isinstance(doc, dict) else None
    return scenario if isinstance(scenario, dict) else None


def scenario_world(log: MissionLog, name: str) -> World:
    """The recorded scenario as the world; ``UnusableLogError`` when there is none or it is unusable."""
    data = recorded_scenario(log)
    if data is None:
        raise UnusableLogError(name, "no scenario in /uuvlab/config (a real or foreign log: try --world log)")
    try:
        return World("scenario", Scenario.from_dict(data))
    except ScenarioError as err:
        raise UnusableLogError(name, f"recorded scenario unusable: {err}") from err


def log_world(log: MissionLog, name: str) -> World:
    """A world reconstructed from the log's data, with the yaw model identified from it."""
    try:
        from uuvlab.resim.identify import identify_yaw
        from uuvlab.resim.reconstruct import world_from_log
    except ImportError as err:
        raise ResimError(f"{name}: a world from the log's data needs uuvlab.resim.identify/reconstruct: {err}") from err
    model = identify_yaw(log)
    rebuilt = world_from_log(log, model)
    details = {k: v for k, v in rebuilt.to_dict().items() if k in ("tunnel", "sensor_noise")}
    return World("log", rebuilt.scenario, tuple(str(n) for n in rebuilt.notes), model, details)


def world_of(log: MissionLog, kind: str, name: str) -> World:
    """The world of ``kind`` ("auto", "scenario" or "log") for ``log``."""
    if kind not in WORLDS:
        raise ResimError(f"unknown world {kind!r}; expected one of {', '.join(WORLDS)}")
    if kind == "scenario" or (kind == "auto" and recorded_scenario(log) is not None):
        return scenario_world(log, name)
    return log_world(log, name)
