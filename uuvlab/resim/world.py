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

import numpy as np

from uuvlab.sim.errors import ScenarioError
from uuvlab.sim.scenarios import Scenario

from .errors import ResimError, UnusableLogError

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog

WorldKind = Literal["auto", "scenario", "log"]
WORLDS: tuple[str, ...] = ("auto", "scenario", "log")

#: The answer on a log another controller flew (issue 23): not a re-run of that run.
FOREIGN_MODE = "what uuvlab's controller would do on this identified vehicle"
#: Formats whose vehicles are flown by their own autopilot (ArduSub): their thruster commands are normalised.
AUTOPILOT_FORMATS = ("dataflash", "tlog")


def flown_by(log: MissionLog) -> str:
    """ "uuvlab" when uuvlab's onboard controller flew the log (its /uuvlab/config is recorded), else "foreign"."""
    if log.meta.format in AUTOPILOT_FORMATS or log.controller_config() is None:
        return "foreign"
    return "uuvlab"


#: ArduSub's neutral PWM and half-range (us): normalised command = (pwm - 1500) / 400
PWM_NEUTRAL_US = 1500.0
PWM_HALF_RANGE_US = 400.0


def thrust_unit(log: MissionLog) -> str:
    """The unit of the log's thruster values: the log's own (``MissionLog.thrust_unit``, from the
    topic map and the reader: "N", "normalised", "pwm_us") and, where it is "unknown" (a foreign
    float), told from the values: all in [-1, 1] is "normalised", all in [900, 2200] is "pwm_us",
    anything else is taken as "N"."""
    thr = log.thrusters
    if not len(thr):
        return "N"
    unit = log.thrust_unit
    if unit != "unknown":
        return unit
    vals = thr[["t1_n", "t2_n", "t3_n", "t4_n"]].to_numpy(float)
    vals = vals[np.isfinite(vals)]
    if len(vals) and float(np.max(np.abs(vals))) <= 1.0:
        return "normalised"
    if len(vals) and float(np.min(vals)) >= 900.0 and float(np.max(vals)) <= 2200.0:
        return "pwm_us"
    return "N"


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
    #: the surge prior (``uuvlab.resim.priors.SurgePrior``) of a reconstructed world; None for a scenario
    surge: Any = None
    #: the model's validation (``uuvlab.resim.validation.ModelValidation``); None for a scenario
    validation: Any = None
    #: "uuvlab" (the log was flown by uuvlab's onboard controller) or "foreign" (another controller:
    #: the answer is what uuvlab's controller would do on the identified vehicle)
    controller: str = "uuvlab"
    ground_truth_read: bool = False

    def describe(self) -> str:
        """One line for people: which world, and what was assumed."""
        if self.kind == "scenario":
            head = f"recorded scenario {self.scenario.name!r} (seed {self.scenario.seed})"
        else:
            head = "reconstructed from the log's data"
            head += " (ground truth read: --use-ground-truth)" if self.ground_truth_read else " (ground truth not read)"
        return head + ("; " + "; ".join(self.notes) if self.notes else "")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: kind, description, notes and the scenario used."""
        return {
            "kind": self.kind,
            "description": self.describe(),
            "notes": list(self.notes),
            "scenario": self.scenario.to_dict(),
            "controller": self.controller,
            "mode": FOREIGN_MODE if self.controller == "foreign" else "re-simulation of the recorded run",
            "ground_truth_read": self.ground_truth_read,
            "surge_prior": None if self.surge is None else self.surge.to_dict(),
            "validation": None if self.validation is None else self.validation.to_dict(),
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


def log_world(
    log: MissionLog,
    name: str,
    *,
    use_ground_truth: bool = False,
    surge_mps: tuple[float, float] | None = None,
    thrust_n_per_unit: float | None = None,
) -> World:
    """A world reconstructed from the log's data, with the yaw model identified from it and validated.

    Refused (``UnusableLogError``, exit 2) when the thrusters are not in newtons and no thrust curve
    (``thrust_n_per_unit``) is given, or when the model cannot be identified (validation's reasons).
    """
    try:
        from uuvlab.resim.identify import IdentificationError, identify_yaw
        from uuvlab.resim.reconstruct import world_from_log
        from uuvlab.resim.validation import validate
    except ImportError as err:
        raise ResimError(f"{name}: a world from the log's data needs uuvlab.resim.identify/reconstruct: {err}") from err
    unit = thrust_unit(log)
    if unit != "N":
        if thrust_n_per_unit is None:
            raise UnusableLogError(
                name,
                f"the thruster commands are {unit} (not newtons), so a what-if in newtons has no meaning on them: "
                "give a thrust curve (--thrust-n-per-unit K, newtons per unit command)",
            )
        log = scaled_thrusts(log, thrust_n_per_unit, unit)
    try:
        model = identify_yaw(log)
    except IdentificationError as err:
        raise UnusableLogError(name, f"the vehicle cannot be identified: {err.missing}") from err
    validation = validate(log, model)
    if not validation.identifiable:
        raise UnusableLogError(name, "the vehicle cannot be identified: " + "; ".join(validation.problems))
    rebuilt = world_from_log(log, model, surge_mps=surge_mps, use_ground_truth=use_ground_truth)
    details = {k: v for k, v in rebuilt.to_dict().items() if k in ("tunnel", "sensor_noise")}
    notes = tuple(str(n) for n in rebuilt.notes)
    controller = flown_by(log)
    if controller == "foreign":
        notes = (f"not flown by uuvlab's controller: the answer is {FOREIGN_MODE}", *notes)
    gt = use_ground_truth and rebuilt.surge is not None and rebuilt.surge.source.startswith("ground truth")
    return World("log", rebuilt.scenario, notes, model, details, rebuilt.surge, validation, controller, gt)


def scaled_thrusts(log: MissionLog, n_per_unit: float, unit: str = "normalised") -> MissionLog:
    """The log with its thruster commands times ``n_per_unit`` (a linear thrust curve: newtons per
    unit of normalised command); PWM values are normalised first (ArduSub's 1500 +- 400 us)."""
    thr = log.thrusters.copy()
    for c in ("t1_n", "t2_n", "t3_n", "t4_n"):
        v = thr[c].astype(float)
        if unit == "pwm_us":
            v = (v - PWM_NEUTRAL_US) / PWM_HALF_RANGE_US
        thr[c] = v * float(n_per_unit)
    return log.with_tables(thrusters=thr)


def world_of(log: MissionLog, kind: str, name: str, **options: Any) -> World:
    """The world of ``kind`` ("auto", "scenario" or "log") for ``log``; ``options`` go to ``log_world``."""
    if kind not in WORLDS:
        raise ResimError(f"unknown world {kind!r}; expected one of {', '.join(WORLDS)}")
    if kind == "scenario" or (kind == "auto" and recorded_scenario(log) is not None):
        return scenario_world(log, name)
    return log_world(log, name, **options)
