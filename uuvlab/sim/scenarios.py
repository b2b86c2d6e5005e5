"""Scenarios as data: every simulated run is one frozen ``Scenario``.

``SCENARIOS`` holds the named ones ``uuvlab simulate --list`` shows. A
scenario says where the vehicle starts, the tunnel, the sensors, the water
(current, yaw gusts), the timing (sensor rates, latencies) and which
controller settings differ from the paper's defaults (none, mostly: the
defaults are Table 5).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

from uuvlab.onboard import ControllerConfig

from .errors import ScenarioError
from .sensors import CompassModel, SonarModel
from .tunnel import Tunnel
from .vehicle import VehicleParams

# A scenario's values to strict JSON (Scenario.to_dict) and back to the types it holds (from_dict).
_NESTED: dict[str, type] = {"sonar": SonarModel, "compass": CompassModel, "vehicle": VehicleParams}
_PAIRS = ("legs", "target_changes", "controller_overrides")


def jsonable(value: Any) -> Any:
    """Tuples to lists, non-finite floats to strings, so json.dumps stays strict JSON."""
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


def _restore(value: Any) -> Any:
    """The inverse of ``jsonable`` for one scalar: "inf" / "-inf" / "nan" strings back to floats."""
    if isinstance(value, str) and value in ("inf", "-inf", "nan"):
        return float(value)
    return value


def field_value(key: str, value: Any) -> Any:
    """One recorded scenario field as the dataclass holds it (nested models, tuples of pairs)."""
    if key in _NESTED:
        model = _NESTED[key]
        if not isinstance(value, Mapping):
            raise ValueError(f"{key} is not an object")
        inner = {k: tuple(v) if isinstance(v, list) else _restore(v) for k, v in value.items()}
        return model(**inner)
    if key in _PAIRS:
        if key == "controller_overrides":
            return tuple((str(k), v) for k, v in value)
        return tuple((float(_restore(a)), float(_restore(b))) for a, b in value)
    return _restore(value)


#: 2026-06-01T00:00:00Z: a fixed start, so the same seed gives the same stamps.
DEFAULT_START_NS = 1_780_272_000 * 1_000_000_000

#: BlueROV2 hull half-width (0.338 m wide): where the probes sit on its sides.
BLUEROV2_PROBE_OFFSET_M = 0.17


@dataclass(frozen=True)
class Scenario:
    """One simulated run.

    Geometry: the tunnel is ``legs`` (length m, compass direction deg) from the
    origin with half-width ``half_width_m``; the vehicle starts ``start_station_m``
    along it, ``start_offset_m`` to the right of the axis (+ right), heading
    ``initial_heading_deg``. The operator's target is ``target_heading_deg`` at the
    start, then ``target_changes`` ((t_s, deg), ...); ``target_follows_axis`` has
    the operator send the axis direction whenever the vehicle's station reaches a
    leg of a different direction (bends).

    ``mode = "paper"`` is the paper's section 4.2: surge speed pinned at
    ``paper_speed_mps``, no sway, yaw from Eq. 8 driven by the controller.

    Water: current ``current_cross_mps`` (+ toward the right wall) and
    ``current_along_mps`` (+ with the vehicle) in the tunnel's frame, the cross
    part varying by ``current_variation_mps`` over ``current_period_s``; yaw gusts
    a first-order Gauss-Markov moment of std ``gust_std_nm`` and correlation
    time ``gust_time_constant_s``, on top of a constant yaw moment ``yaw_disturbance_nm``
    (a world reconstructed from a log carries its identified disturbance there).

    Timing: the compass samples at ``compass_rate_hz``; the sonar makes frames at
    ``sonar_rate_hz``, the four probes firing in sequence a quarter frame apart.
    Messages reach the node and the recorder after ``transport_latency_s``; the
    node's outputs are published ``compute_latency_s`` after their input arrived.
    ``recorder_jitter_s`` > 0 adds independent uniform [0, jitter) delays for the
    node and for the recorder, so the recorder's order differs from the node's.
    """

    name: str
    description: str
    mode: str = "full"
    duration_s: float = 60.0
    seed: int = 1
    legs: tuple[tuple[float, float], ...] = ((160.0, 0.0),)
    half_width_m: float = 3.25
    start_station_m: float = 5.0
    start_offset_m: float = 0.0
    initial_heading_deg: float = 0.0
    initial_surge_mps: float = 0.0
    target_heading_deg: float = 0.0
    target_changes: tuple[tuple[float, float], ...] = ()
    target_follows_axis: bool = False
    paper_speed_mps: float = 1.0
    compass_rate_hz: float = 20.0
    sonar_rate_hz: float = 10.0
    sonar: SonarModel = field(default_factory=SonarModel)
    compass: CompassModel = field(default_factory=CompassModel)
    current_cross_mps: float = 0.0
    current_along_mps: float = 0.0
    current_variation_mps: float = 0.0
    current_period_s: float = 60.0
    gust_std_nm: float = 0.0
    gust_time_constant_s: float = 1.0
    yaw_disturbance_nm: float = 0.0
    transport_latency_s: float = 0.002
    compute_latency_s: float = 0.001
    recorder_jitter_s: float = 0.0
    internal_step_s: float = 0.01
    start_time_ns: int = DEFAULT_START_NS
    vehicle: VehicleParams = field(default_factory=VehicleParams)
    controller_overrides: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        if self.mode not in ("full", "paper"):
            raise ScenarioError(f"scenario {self.name!r}: mode must be 'full' or 'paper', got {self.mode!r}")
        if not 10.0 <= self.compass_rate_hz <= 50.0:
            raise ScenarioError(f"scenario {self.name!r}: compass rate must be 10-50 Hz, got {self.compass_rate_hz:g}")
        if not 1.0 <= self.sonar_rate_hz <= 50.0:
            raise ScenarioError(f"scenario {self.name!r}: sonar rate must be 1-50 Hz, got {self.sonar_rate_hz:g}")
        if not (self.duration_s > 0 and math.isfinite(self.duration_s)):
            raise ScenarioError(f"scenario {self.name!r}: duration must be > 0 s, got {self.duration_s!r}")
        if not 0 < self.internal_step_s <= 0.05:
            raise ScenarioError(f"scenario {self.name!r}: internal step must be in (0, 0.05] s")
        for key in (
            "transport_latency_s",
            "compute_latency_s",
            "recorder_jitter_s",
            "gust_std_nm",
            "current_variation_mps",
            "initial_surge_mps",
        ):
            value = getattr(self, key)
            if not (math.isfinite(value) and value >= 0):
                raise ScenarioError(f"scenario {self.name!r}: {key} must be a finite number >= 0, got {value!r}")
        if not abs(self.start_offset_m) < self.half_width_m:
            raise ScenarioError(
                f"scenario {self.name!r}: the start ({self.start_offset_m:g} m off the axis) "
                f"is not inside the tunnel (half-width {self.half_width_m:g} m)"
            )
        for dotted, _value in self.controller_overrides:
            if not isinstance(dotted, str):
                raise ScenarioError(f"scenario {self.name!r}: bad controller override key {dotted!r}")

    def tunnel(self) -> Tunnel:
        """The tunnel of this scenario."""
        return Tunnel.with_bends(self.legs, self.half_width_m)

    def controller_config(self) -> ControllerConfig:
        """The paper's defaults with this scenario's overrides (tunnel half-width, probe geometry...)."""
        try:
            return ControllerConfig().with_overrides(dict(self.controller_overrides))
        except ValueError as err:
            raise ScenarioError(f"scenario {self.name!r}: {err}") from err

    def with_options(
        self,
        *,
        seed: int | None = None,
        duration_s: float | None = None,
        compass_rate_hz: float | None = None,
        sonar_rate_hz: float | None = None,
    ) -> Scenario:
        """A copy with the command-line options applied (None keeps the scenario's value)."""
        changes: dict[str, Any] = {}
        if seed is not None:
            changes["seed"] = seed
        if duration_s is not None:
            changes["duration_s"] = duration_s
        if compass_rate_hz is not None:
            changes["compass_rate_hz"] = compass_rate_hz
        if sonar_rate_hz is not None:
            changes["sonar_rate_hz"] = sonar_rate_hz
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (the "scenario" entry of /uuvlab/config)."""
        data: dict[str, Any] = jsonable(asdict(self))
        # Added for re-simulation after the datasets were recorded: written only when set,
        # so a run without one records the same config, byte for byte, as before
        # (from_dict gives the default back for a missing key).
        if not data.get("yaw_disturbance_nm"):
            data.pop("yaw_disturbance_nm", None)
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Scenario:
        """The scenario a ``to_dict()`` came from (a log's recorded "scenario"), value for value.

        Raises ``ScenarioError`` naming the key when the dict is not one ``to_dict`` writes.
        """
        if not isinstance(data, Mapping):
            raise ScenarioError("the recorded scenario is not a JSON object")
        known = {f.name: f for f in fields(cls)}
        unknown = sorted(set(data) - set(known))
        if unknown:
            raise ScenarioError(f"the recorded scenario has unknown keys: {', '.join(unknown)}")
        kw: dict[str, Any] = {}
        try:
            for key, value in data.items():
                kw[key] = field_value(key, value)
            return cls(**kw)
        except (TypeError, ValueError, KeyError) as err:
            raise ScenarioError(f"the recorded scenario is unusable: {err}") from err


# --- the named scenarios --------------------------------------------------------------

# Full-dynamics runs in the 160 m x 6.5 m pool share this: BlueROV2 probe mounts on the
# hull sides (and the planner told so), a 40 N cruise surge (about 0.48 m/s), 5 mm range
# noise, 0.3 deg compass noise, 1 % single sonar dropouts, a weak varying cross current
# and yaw gusts. Table 5 gains untouched; the compass at 20 Hz (see datasets/README.md
# for what the gains do at 10 Hz).
_POOL_OVERRIDES: tuple[tuple[str, Any], ...] = (
    ("planner.probe_lateral_offset_m", BLUEROV2_PROBE_OFFSET_M),
    ("cruise_surge_n", 40.0),
)
_POOL_SONAR = SonarModel(lateral_offset_m=BLUEROV2_PROBE_OFFSET_M, noise_std_m=0.005, dropout_probability=0.01)
_POOL_COMPASS = CompassModel(noise_std_deg=0.3)
_POOL: dict[str, Any] = dict(
    mode="full",
    duration_s=90.0,
    compass_rate_hz=20.0,
    sonar=_POOL_SONAR,
    compass=_POOL_COMPASS,
    current_cross_mps=0.01,
    current_variation_mps=0.01,
    current_period_s=40.0,
    gust_std_nm=0.3,
    gust_time_constant_s=1.5,
    controller_overrides=_POOL_OVERRIDES,
)


def _pool(name: str, description: str, **kw: Any) -> Scenario:
    opts = dict(_POOL)
    opts.update(kw)
    return Scenario(name, description, **opts)


def _paper(name: str, description: str, **kw: Any) -> Scenario:
    # The planner samples every 0.1 s as in section 4.2; the compass (and so the PID) runs
    # at 20 Hz because Table 5 with the BlueROV2 yaw inertia limit-cycles at 10 Hz.
    return Scenario(name, description, mode="paper", duration_s=60.0, compass_rate_hz=20.0, sonar_rate_hz=10.0, **kw)


# The paper's three starting poses (section 4.3), each with its tunnel axis (= target)
# direction: the paper-mode runs and the pool runs that restage a case share them.
_CASE_I: dict[str, Any] = dict(
    start_offset_m=-1.0, initial_heading_deg=350.0, target_heading_deg=15.0, legs=((160.0, 15.0),)
)
_CASE_II: dict[str, Any] = dict(
    start_offset_m=1.0, initial_heading_deg=310.0, target_heading_deg=325.0, legs=((160.0, 325.0),)
)
_CASE_III: dict[str, Any] = dict(
    start_offset_m=0.1, initial_heading_deg=325.0, target_heading_deg=335.0, legs=((160.0, 335.0),)
)

_ALL = (
    # Section 4.2 / Fig. 12, with the section 4.3 headings (Case I: 350 deg with the axis
    # at 15 deg, Fig. 17's initial alpha3 of 25 deg).
    _paper(
        "paper-case-1",
        "paper mode, Case I: 1 m left of the axis, heading 350 deg, axis/target 15 deg",
        **_CASE_I,
    ),
    _paper(
        "paper-case-2",
        "paper mode, Case II: 1 m right of the axis, heading 310 deg, axis/target 325 deg",
        **_CASE_II,
    ),
    _paper(
        "paper-case-3",
        "paper mode, Case III: 0.1 m right of the axis, heading 325 deg, axis/target 335 deg",
        **_CASE_III,
    ),
    _pool(
        "pool-case-1",
        "pool, full dynamics: Case I start (0.8 m left, 350 -> 0 deg), noise, current, gusts",
        start_offset_m=-0.8,
        initial_heading_deg=350.0,
        target_heading_deg=0.0,
    ),
    _pool(
        "pool-case-2",
        "pool, full dynamics: Case II start (1 m right, 310 -> 325 deg), noise, current, gusts",
        **_CASE_II,
        seed=2,
    ),
    _pool(
        "pool-case-3",
        "pool, full dynamics: Case III start (near the axis, 325 -> 335 deg), noise, current, gusts",
        **_CASE_III,
        seed=3,
    ),
    _pool(
        "pool-compass-10hz",
        "pool, Case II start, compass at 10 Hz (Table 5 gains near their limit)",
        **_CASE_II,
        compass_rate_hz=10.0,
        seed=4,
    ),
    _pool(
        "pool-compass-50hz",
        "pool, Case II start, compass at 50 Hz",
        **_CASE_II,
        compass_rate_hz=50.0,
        seed=5,
    ),
    _pool(
        "pool-calm",
        "pool, 1.5 m left, heading 10 deg left, no noise, no current, no gusts",
        start_offset_m=-1.5,
        initial_heading_deg=350.0,
        target_heading_deg=0.0,
        sonar=replace(_POOL_SONAR, noise_std_m=0.0, dropout_probability=0.0),
        compass=CompassModel(),
        current_cross_mps=0.0,
        current_variation_mps=0.0,
        gust_std_nm=0.0,
        seed=6,
    ),
    _pool(
        "pool-cross-current",
        "pool, strong cross current (0.06 m/s toward the right wall): the vehicle crabs",
        start_offset_m=-0.5,
        initial_heading_deg=0.0,
        target_heading_deg=0.0,
        current_cross_mps=0.06,
        seed=7,
    ),
    _pool(
        "pool-dropout-burst",
        "pool, all four probes silent from 20 s to 26 s (plan held), 3 % single dropouts",
        start_offset_m=1.0,
        initial_heading_deg=5.0,
        target_heading_deg=0.0,
        sonar=replace(_POOL_SONAR, dropout_probability=0.03, burst_start_s=20.0, burst_end_s=26.0),
        seed=8,
    ),
    _pool(
        "pool-dead-probe",
        "pool, stern_left probe dead: one-side planning from the right wall and R",
        start_offset_m=-1.0,
        initial_heading_deg=355.0,
        target_heading_deg=0.0,
        sonar=replace(_POOL_SONAR, dead_probe="stern_left"),
        seed=9,
    ),
    _pool(
        "pool-compass-bias",
        "pool, compass reads 2 deg high (the planner steers by the walls; the metrics see it)",
        start_offset_m=0.8,
        initial_heading_deg=3.0,
        target_heading_deg=0.0,
        compass=replace(_POOL_COMPASS, bias_deg=2.0),
        seed=10,
    ),
    _pool(
        "pool-uncompensated-temperature",
        "pool, water 8 degC but probes compensate for 25 degC: every range 2.9 % long",
        start_offset_m=-0.8,
        initial_heading_deg=352.0,
        target_heading_deg=0.0,
        sonar=replace(_POOL_SONAR, water_temperature_c=8.0, compensation_temperature_c=25.0),
        seed=11,
    ),
    _pool(
        "pool-paper-rule",
        'pool, Case I start, planner rule = "paper" (Eqs. 19-21 with Table 3)',
        **_CASE_I,
        controller_overrides=_POOL_OVERRIDES + (("planner.rule", "paper"),),
        seed=12,
    ),
    _pool(
        "pool-recorder-jitter",
        "pool, Case III start, node and recorder latencies jitter by up to 20 ms",
        **_CASE_III,
        recorder_jitter_s=0.02,
        seed=13,
    ),
    _pool(
        "tunnel-bend",
        "tunnel with a 30 deg bend to the right 20 m in (6 legs of 5 deg), target follows the axis",
        legs=((20.0, 0.0),) + tuple((2.0, 5.0 * k) for k in range(1, 7)) + ((60.0, 30.0),),
        start_offset_m=-0.5,
        initial_heading_deg=0.0,
        target_heading_deg=0.0,
        target_follows_axis=True,
        duration_s=120.0,
        seed=14,
    ),
    # Identification's excitation (docs/identification.md): the default runs pin M_psi down, but
    # the damping curve within 15 % needs minutes of closed-loop running, not turns.
    _pool(
        "pool-long",
        "pool, Case II start, five minutes: enough running to identify the yaw damping curve",
        **_CASE_II,
        duration_s=300.0,
        seed=15,
    ),
)

SCENARIOS: dict[str, Scenario] = {s.name: s for s in _ALL}


def get_scenario(name: str) -> Scenario:
    """The named scenario, or ``ScenarioError`` listing the names there are."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ScenarioError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}") from None
