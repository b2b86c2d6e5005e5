"""A simulator world rebuilt from a log's own data (issue 13, ``world="log"``).

For a log without a recorded scenario (a real vehicle, a foreign log): the tunnel from the
recorded plans' sonar frames (half-width from both sides' ranges, the vehicle's place from
their difference, the axis direction from heading + alpha1: straight unless it drifts, then
legs that follow it), the start pose from the first frame and reading, the sensor noise from
the readings, the yaw row from an identified ``YawModel``, surge and sway the simulator's
defaults unless the log holds velocities (ground truth). ``notes`` say what was assumed.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from uuvlab.logs.model import MissionLog
from uuvlab.onboard import PROBES, ControllerConfig, wrap180, wrap360
from uuvlab.sim.scenarios import Scenario
from uuvlab.sim.sensors import CompassModel, SonarModel
from uuvlab.sim.vehicle import VehicleParams

from .identify import IdentificationError, YawModel
from .priors import SurgePrior, surge_params, surge_prior

Array = npt.NDArray[np.float64]

#: A bend: the axis direction moves by more than BEND_MIN_DEG between 2 s medians (_BIN_S); stretches within
#: LEG_MERGE_DEG share a leg. _MARGIN_M of tunnel after the last frame: a re-run may travel further.
BEND_MIN_DEG, LEG_MERGE_DEG, _BIN_S, _MARGIN_M, _START_STATION_M = 3.0, 1.0, 2.0, 40.0, 5.0


@dataclass(frozen=True)
class SensorNoise:
    """Sensor levels estimated from the recorded readings."""

    compass_noise_std_deg: float
    range_noise_std_m: float
    dropout_probability: float
    dead_probe: str | None
    compass_rate_hz: float
    sonar_rate_hz: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return asdict(self)


@dataclass(frozen=True)
class TunnelEstimate:
    """The tunnel seen by the sonar: half-width, the legs (length m, direction deg), the start offset."""

    half_width_m: float
    legs: tuple[tuple[float, float], ...]
    bend: bool
    start_offset_m: float
    frames_used: int
    cross_current_mps: float = 0.0


@dataclass(frozen=True)
class ReconstructedWorld:
    """A scenario the simulator can run, rebuilt from a log, with what was assumed."""

    scenario: Scenario
    tunnel: TunnelEstimate
    sensor_noise: SensorNoise
    model: YawModel
    notes: tuple[str, ...]
    surge: SurgePrior | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: the scenario, the tunnel and noise estimates, the model, the notes."""
        tunnel = asdict(self.tunnel)
        tunnel["legs"] = [list(leg) for leg in self.tunnel.legs]
        return {
            "scenario": self.scenario.to_dict(),
            "tunnel": tunnel,
            "sensor_noise": asdict(self.sensor_noise),
            "model": self.model.to_dict(),
            "notes": list(self.notes),
            "surge_prior": None if self.surge is None else self.surge.to_dict(),
        }


# --- sonar frames -> the tunnel ---------------------------------------------------------


def _frames(log: MissionLog) -> dict[str, Array]:
    """The recorded plans' frames as arrays: ranges (NaN outside the probe window), alpha1, heading."""
    plan = log.plan
    if not len(plan):
        return {}
    rg = log.ranges
    lo, hi = (float(rg["min_range_m"].min()), float(rg["max_range_m"].max())) if len(rg) else (0.0, math.inf)
    out = {}
    for p in PROBES:
        r = plan[f"{p}_range_m"].to_numpy(float)
        out[p] = np.where(np.isfinite(r) & (r >= lo) & (r <= hi), r, np.nan)
    out["t_s"] = plan["t_s"].to_numpy(float)
    out["alpha1_rad"] = np.radians(plan["alpha1_deg"].to_numpy(float))
    # The heading the plan used: desired = heading + alpha3 (DESIGN 2).
    out["heading_deg"] = plan["desired_heading_deg"].to_numpy(float) - plan["alpha3_deg"].to_numpy(float)
    return out


def _side_ok(fr: dict[str, Array], side: str) -> npt.NDArray[np.bool_]:
    """Frames whose two probes of one side read a wall (and whose alpha1 is known)."""
    return np.isfinite(fr[f"bow_{side}"]) & np.isfinite(fr[f"stern_{side}"]) & np.isfinite(fr["alpha1_rad"])


def _axis_legs(
    fr: dict[str, Array], ok: npt.NDArray[np.bool_], station: Any
) -> tuple[tuple[tuple[float, float], ...], bool]:
    """Legs of the tunnel from the axis direction (heading + alpha1) over 2 s stretches.

    ``station(t)`` is the distance along the tunnel at log time t (from the surge model).
    """
    h, a, t = fr["heading_deg"][ok], fr["alpha1_rad"][ok], fr["t_s"][ok]
    ref = wrap360(float(h[0]) + math.degrees(float(a[0])))
    rel = np.array([wrap180(float(x) + math.degrees(float(y)) - ref) for x, y in zip(h, a, strict=True)])
    edges = np.arange(t[0], t[-1] + _BIN_S, _BIN_S)
    inside = [(e, rel[(t >= e) & (t < e + _BIN_S)]) for e in edges]
    raw = [(e, float(np.median(r))) for e, r in inside if len(r) >= 5]
    # A running median of three: one stretch of a limit cycle or around a dropout burst is no bend.
    med = [(e, float(np.median([m for _e, m in raw[max(i - 1, 0) : i + 2]]))) for i, (e, _m) in enumerate(raw)]
    end = float(station(t[-1])) + _MARGIN_M
    if max(m for _e, m in med) - min(m for _e, m in med) <= BEND_MIN_DEG:
        return ((end, wrap360(ref + float(np.median(rel)))),), False
    legs: list[list[float]] = []
    for e, m in med:
        s_end = float(station(e + _BIN_S))
        if legs and abs(m - legs[-1][1]) < LEG_MERGE_DEG:
            legs[-1][0] = s_end
        else:
            legs.append([s_end, m])
    legs[-1][0] = end
    # Each leg as (length, direction): its end station less the previous leg's.
    return tuple((leg[0] - (legs[i - 1][0] if i else 0.0), wrap360(ref + leg[1])) for i, leg in enumerate(legs)), True


def estimate_tunnel(log: MissionLog, config: ControllerConfig, station: Any) -> tuple[TunnelEstimate, list[str]]:
    """The tunnel from the plans' sonar frames (see the module docstring), and what was assumed."""
    fr, o, r_cfg = _frames(log), config.planner.probe_lateral_offset_m, config.planner.tunnel_half_width_m
    right, left = (_side_ok(fr, "right"), _side_ok(fr, "left")) if fr else (np.zeros(0, bool),) * 2
    both = right & left
    if both.sum() >= 5:
        cos_a = np.cos(fr["alpha1_rad"][both])
        # Beams are perpendicular to the hull: a wall L away along a beam is L cos(alpha1) away.
        width = (0.5 * sum(fr[p][both] for p in PROBES) + 2.0 * o) * cos_a
        half = float(np.median(width)) / 2.0
        x = 0.25 * (fr["bow_left"] + fr["stern_left"] - fr["bow_right"] - fr["stern_right"])[both] * cos_a
        ok, how = both, f"the median over {int(both.sum())} frames of both sides' ranges (+ the {o:g} m probe mounts)"
    elif max(right.sum(), left.sum()) >= 5:
        side, ok = ("right", right) if right.sum() >= left.sum() else ("left", left)
        dist = (0.5 * (fr[f"bow_{side}"] + fr[f"stern_{side}"])[ok] + o) * np.cos(fr["alpha1_rad"][ok])
        half, x = r_cfg, (r_cfg - dist if side == "right" else dist - r_cfg)
        how = f"the recorded planner half-width (only the {side} side reads a wall); the offset from that side"
    else:
        heading = float(log.heading["heading_deg"].iloc[0])
        note = f"no plan reads a wall on one side: a straight tunnel of half-width {r_cfg:g} m (the planner's) "
        note += "along the first compass heading, the vehicle starting on its axis"
        legs: tuple[tuple[float, float], ...] = (
            (float(station(float(log.heading["t_s"].max()))) + _MARGIN_M, wrap360(heading)),
        )
        return TunnelEstimate(r_cfg, legs, False, 0.0, 0), [note]
    # The first frame: the vehicle may turn fast at the start, so later frames are not the start.
    start = float(np.clip(x[0], -0.95 * half, 0.95 * half))
    legs, bend = _axis_legs(fr, ok, station)
    shape = (
        f"a bend: {len(legs)} legs follow the axis direction (heading + alpha1, moving > {BEND_MIN_DEG:g} deg)"
        if bend
        else f"straight along {legs[0][1]:.2f} deg (heading + alpha1 stays within {BEND_MIN_DEG:g} deg: no bend shows)"
    )
    notes = [f"tunnel half-width {half:.3f} m: {how}; {shape}; start {start:+.3f} m off the axis (the first frame)"]
    current, how_c = _cross_current(fr["t_s"][ok], x, fr["alpha1_rad"][ok], station)
    return TunnelEstimate(half, legs, bend, start, int(ok.sum()), current), [*notes, how_c]


def _cross_current(t: Array, x: Array, alpha1: Array, station: Any) -> tuple[float, str]:
    """The steady cross current (+ right) over the second half: the vehicle crabs into it, so with no sway
    relative to the water ``dx/dt = -u sin(alpha1) + c`` (alpha1 > 0: the bow points left)."""
    late = t >= t[0] + 0.5 * (t[-1] - t[0])
    if late.sum() < 10 or t[-1] - t[0] < 10.0:
        return 0.0, "no water current (the run is too short to see one)"
    t0, t1 = float(t[late][0]), float(t[-1])
    speed = (float(station(t1)) - float(station(t0))) / (t1 - t0)
    c = float(np.polyfit(t[late], x[late], 1)[0]) + speed * float(np.mean(np.sin(alpha1[late])))
    return c, f"cross current {c:+.4f} m/s: the crab angle of the run's second half at {speed:.3f} m/s; none along"


def _rate_hz(stamps_ns: Array) -> float:
    """1 / the median interval between stamps (NaN with fewer than two)."""
    step = float(np.median(np.diff(np.sort(stamps_ns)))) / 1e9 if len(stamps_ns) > 1 else 0.0
    return 1.0 / step if step > 0 else math.nan


def _range_noise_m(fr: dict[str, Array]) -> float:
    """Range noise from the frames: bow + stern of one side cancels the turn, its second difference the path.

    For white noise of std s the second difference of a two-probe sum has std sqrt(12) s; a robust
    (median absolute deviation) spread keeps the odd reflection out.
    """
    spreads = []
    for side in ("right", "left") if fr else ():
        ok = _side_ok(fr, side)
        if ok.sum() >= 5:
            d2 = np.diff(fr[f"bow_{side}"][ok] + fr[f"stern_{side}"][ok], 2)
            spreads.append(1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / math.sqrt(12.0))
    return float(np.mean(spreads)) if spreads else 0.0


def estimate_sensors(
    log: MissionLog, model: YawModel, config: ControllerConfig
) -> tuple[SensorNoise, SonarModel, list[str]]:
    """Compass and sonar levels and rates from the recorded readings, the probes' model, and what was assumed."""
    compass_hz = _rate_hz(log.heading["stamp_ns"].to_numpy(np.int64))
    rg = log.ranges
    counts = {p: int((rg["probe"] == p).sum()) for p in PROBES} if len(rg) else dict.fromkeys(PROBES, 0)
    rates = [_rate_hz(rg.loc[rg["probe"] == p, "stamp_ns"].to_numpy(np.int64)) for p in PROBES if counts[p] > 1]
    sonar_hz = float(np.nanmedian(rates)) if rates and not np.all(np.isnan(rates)) else 10.0
    expected = max(log.meta.duration_s * sonar_hz, 1.0)
    dead = [p for p in PROBES if counts[p] < 0.01 * expected]
    alive = [min(counts[p] / expected, 1.0) for p in PROBES if p not in dead]
    drop = float(np.clip(1.0 - np.mean(alive), 0.0, 0.5)) if alive else 0.0
    noise = SensorNoise(
        compass_noise_std_deg=model.fit.heading_residual_std_deg,
        range_noise_std_m=_range_noise_m(_frames(log)),
        dropout_probability=drop,
        dead_probe=dead[0] if len(dead) == 1 else None,
        compass_rate_hz=float(np.clip(compass_hz, 10.0, 50.0)) if math.isfinite(compass_hz) else 20.0,
        sonar_rate_hz=float(np.clip(sonar_hz, 1.0, 50.0)),
    )
    notes = [
        f"compass noise {noise.compass_noise_std_deg:.3f} deg (the yaw fit's residual); no compass bias (not told "
        f"from the walls' direction); range noise {noise.range_noise_std_m * 1000:.1f} mm (second differences of bow "
        f"+ stern); dropouts {100 * noise.dropout_probability:.1f} % against {noise.sonar_rate_hz:g} Hz frames"
    ]
    if dead:
        kept = f"{noise.dead_probe} dead in the world" if noise.dead_probe else "the world has one dead at most"
        notes.append(f"probes that recorded (almost) nothing: {', '.join(dead)}; {kept}")
    pl = config.planner
    sonar = SonarModel(
        separation_m=pl.probe_separation_m,
        lateral_offset_m=pl.probe_lateral_offset_m,
        min_range_m=float(rg["min_range_m"].min()) if len(rg) else pl.min_range_m,
        max_range_m=float(rg["max_range_m"].max()) if len(rg) else pl.max_range_m,
        noise_std_m=noise.range_noise_std_m,
        dropout_probability=noise.dropout_probability,
        dead_probe=noise.dead_probe,
    )
    return noise, sonar, notes


def _latencies(log: MissionLog) -> tuple[float, float]:
    """(transport, compute) latency, s: the least recorder delay of compass readings and of commands."""

    def least(tab: Any, default: float) -> float:
        return float(np.min(tab["log_time_ns"] - tab["stamp_ns"])) / 1e9 if len(tab) else default

    transport = max(least(log.heading, 0.002), 0.0)
    return transport, max(least(log.control, transport + 0.001) - transport, 0.0)


_WATER_NOTE = "no recorder jitter; the current steady (its variation and the along part are not observable)"


# --- the vehicle, the operator, the controller ----------------------------------------------


def yaw_params(model: YawModel, base: VehicleParams) -> tuple[VehicleParams, list[str]]:
    """``base`` with the identified yaw row: M_psi all in the inertia, damping kept >= 0 (a negative
    term would let the simulated rate run away: the curve is refitted with the other term alone)."""
    nr, nrr, notes = model.yaw_damping_linear.value, model.yaw_damping_quadratic.value, []
    top = math.radians(max(model.fit.yaw_rate_p99_dps, 1.0))
    if 0 < nrr and -0.05 * top * nrr < nr < 0:
        nr, notes = 0.0, [f"identified N_r {nr:.2e} < 0 but negligible over the rates the run saw: 0"]
    elif nr < 0 or nrr < 0:
        r = np.linspace(0.0, top, 50)
        curve = nr * r + nrr * r * r
        lin, quad = (max(float(curve @ b) / float(b @ b), 0.0) for b in (r, r * r))
        nr, nrr = (lin, 0.0) if np.sum((curve - lin * r) ** 2) < np.sum((curve - quad * r * r) ** 2) else (0.0, quad)
        was = f"N_r {model.yaw_damping_linear.value:.3f}, N_r|r| {model.yaw_damping_quadratic.value:.3f}"
        notes.append(f"identified {was} has a negative term: refitted over the rates the run saw")
    m = model.yaw_inertia_kgm2.value
    notes.append(
        f"yaw row simulated with M_psi {m:.4g} kg m^2, N_r {nr:.4g}, N_r|r| {nrr:.4g} (identified by {model.method})"
    )
    return replace(
        base, yaw_inertia_kgm2=m, added_inertia_yaw_kgm2=0.0, linear_damping_yaw=nr, quadratic_damping_yaw=nrr
    ), notes


def _station_of(surge: dict[str, Any], force_n: float, t0_s: float, duration_s: float) -> Any:
    """Station along the tunnel (m) at log time t: the start plus the surge model's distance."""
    if surge["mode"] == "paper":
        return lambda t: _START_STATION_M + surge["paper_speed_mps"] * max(t - t0_s, 0.0)
    p: VehicleParams = surge["vehicle"]
    dt, u, dist = 0.05, surge.get("initial_surge_mps", 0.0), [0.0]
    for _ in range(int((duration_s + 10.0) / dt)):
        u += dt * (force_n - p.linear_damping_surge * u - p.quadratic_damping_surge * u * abs(u)) / p.m_x
        dist.append(dist[-1] + dt * u)
    return lambda t: _START_STATION_M + float(np.interp(t, t0_s + dt * np.arange(len(dist)), dist))


def surge_world(
    log: MissionLog,
    config: ControllerConfig,
    params: VehicleParams,
    given: tuple[float, float] | None = None,
    use_ground_truth: bool = False,
) -> tuple[dict[str, Any], list[str]]:
    """Mode, surge settings, vehicle params and the surge prior (``uuvlab.resim.priors``).

    Ground-truth velocities (``/sim/*``: a simulator's, never a real vehicle's) are read only when
    ``use_ground_truth``; otherwise the speed is the prior's (given, the walls, or the cruise thrust).
    """
    force = config.cruise_surge_n
    if use_ground_truth and given is None:
        u, v = (log.ground_truth[c].to_numpy(float) for c in ("surge_mps", "sway_mps"))
        u, v = u[np.isfinite(u)], v[np.isfinite(v)]
        if len(u) >= 10:
            return _ground_truth_surge(u, v, force, params)
    prior = surge_prior(log, force, params, given)
    vehicle = surge_params(params, force, prior.value_mps)
    note = (
        f"{prior.describe()}: full dynamics, surge damping refitted to it at {force:g} N, starting at "
        f"{prior.initial_mps:.3f} m/s; sway the simulator's default; no current along (the walls show the speed "
        "over ground); ground truth not read (--use-ground-truth to read /sim/*)"
    )
    return {"mode": "full", "vehicle": vehicle, "initial_surge_mps": prior.initial_mps, "prior": prior}, [note]


def _ground_truth_surge(u: Array, v: Array, force: float, params: VehicleParams) -> tuple[dict[str, Any], list[str]]:
    """The surge world from ground-truth velocities (asked for with --use-ground-truth)."""
    if float(np.std(u)) < 1e-9 and float(np.max(np.abs(v), initial=0.0)) < 1e-12:
        note = f"ground truth (read: --use-ground-truth) holds surge at {float(u[0]):g} m/s with no sway: the paper's kinematic mode"
        prior = SurgePrior(
            float(u[0]), float(u[0]), float(u[0]), "ground truth (--use-ground-truth)", float(u[0]), True
        )
        return {"mode": "paper", "paper_speed_mps": float(u[0]), "vehicle": params, "prior": prior}, [note]
    steady, how = float(np.median(u[len(u) // 2 :])), "surge damping the simulator's default"
    if steady > 0 and force > params.linear_damping_surge * steady:
        params = replace(params, quadratic_damping_surge=(force - params.linear_damping_surge * steady) / steady**2)
        how = f"surge quadratic damping {params.quadratic_damping_surge:.1f} from {steady:.3f} m/s at {force:g} N"
    note = (
        f"ground-truth velocities (read: --use-ground-truth): full dynamics, starting at {float(u[0]):.3f} m/s; "
        f"{how}; sway the default"
    )
    prior = SurgePrior(steady, steady, steady, "ground truth (--use-ground-truth)", float(u[0]), True)
    return {"mode": "full", "vehicle": params, "initial_surge_mps": float(u[0]), "prior": prior}, [note]


def _overrides(config: ControllerConfig) -> tuple[tuple[str, Any], ...]:
    """The recorded controller config as dotted overrides of the defaults."""
    rec, default = config.to_dict(), ControllerConfig().to_dict()
    out: list[tuple[str, Any]] = []
    for key, value in rec.items():
        if isinstance(value, dict):
            out.extend((f"{key}.{k}", v) for k, v in value.items() if default[key].get(k) != v)
        elif default.get(key) != value:
            out.append((key, value))
    return tuple(out)


def _targets(log: MissionLog, t0_ns: int, bend: bool) -> tuple[dict[str, Any], list[str]]:
    """The operator's target heading at the start and its changes (or following the axis in a bend)."""
    tg = log.target.sort_values("stamp_ns", kind="stable")
    if not len(tg):
        first = float(log.heading["heading_deg"].iloc[0])
        return {"target_heading_deg": first}, [f"no target recorded: the first compass heading {first:.2f} deg"]
    heads = tg["heading_deg"].to_numpy(float)
    times = (tg["stamp_ns"].to_numpy(np.int64) - t0_ns) / 1e9
    later = tuple((float(t), float(h)) for t, h in zip(times[1:], heads[1:], strict=True) if t > 0)
    if bend and later:
        note = "the recorded targets change in the bend: the operator follows the axis (target_follows_axis)"
        return {"target_heading_deg": float(heads[0]), "target_follows_axis": True}, [note]
    return {"target_heading_deg": float(heads[0]), "target_changes": later}, []


def world_from_log(
    log: MissionLog, model: YawModel, *, surge_mps: tuple[float, float] | None = None, use_ground_truth: bool = False
) -> ReconstructedWorld:
    """The world a log was recorded in, as far as its own data tell (module docstring), with notes.

    ``surge_mps``: the user's surge speed (lo, hi) (``--surge-mps``); ``use_ground_truth``: read
    ``/sim/*`` velocities (a simulator's ground truth; never by default)."""
    if not len(log.heading):
        raise IdentificationError(log.meta.path, "no compass readings (/compass/heading)")
    config, notes = log.controller_config(), []
    if config is None:
        config, notes = ControllerConfig(), ["no usable recorded controller config: the paper's defaults"]
    vehicle, yaw_notes = yaw_params(model, VehicleParams())
    surge, surge_notes = surge_world(log, config, vehicle, surge_mps, use_ground_truth)
    t_first = float(log.heading["t_s"].min())
    station = _station_of(surge, config.cruise_surge_n, t_first, float(log.heading["t_s"].max()) - t_first)
    tunnel, tunnel_notes = estimate_tunnel(log, config, station)
    sensors, sonar, sensor_notes = estimate_sensors(log, model, config)
    hd = log.heading.sort_values("stamp_ns", kind="stable")
    t0_ns = int(hd["stamp_ns"].iloc[0])
    targets, target_notes = _targets(log, t0_ns, tunnel.bend)
    transport, compute = _latencies(log)
    tau = model.disturbance_time_constant_s
    name = log.meta.path.rstrip("/").rsplit("/", 1)[-1]
    scenario = Scenario(
        name=f"log:{name}",
        description=f"reconstructed from {log.meta.path}",
        mode=surge["mode"],
        duration_s=float(hd["stamp_ns"].iloc[-1] - t0_ns) / 1e9,
        legs=tunnel.legs,
        half_width_m=tunnel.half_width_m,
        start_station_m=_START_STATION_M,
        start_offset_m=tunnel.start_offset_m,
        initial_heading_deg=float(hd["heading_deg"].iloc[0]),
        initial_surge_mps=surge.get("initial_surge_mps", 0.0),
        paper_speed_mps=surge.get("paper_speed_mps", 1.0),
        compass_rate_hz=sensors.compass_rate_hz,
        sonar_rate_hz=sensors.sonar_rate_hz,
        sonar=sonar,
        compass=CompassModel(noise_std_deg=sensors.compass_noise_std_deg),
        gust_std_nm=model.disturbance_std_nm,
        gust_time_constant_s=tau if math.isfinite(tau) else 1.0,
        yaw_disturbance_nm=model.disturbance_moment_nm.value,
        current_cross_mps=tunnel.cross_current_mps,
        transport_latency_s=transport,
        compute_latency_s=compute,
        start_time_ns=t0_ns,
        vehicle=surge["vehicle"],
        controller_overrides=_overrides(config),
        **targets,
    )
    notes += [f"identification warning: {w}" for w in model.warnings]
    notes += yaw_notes + surge_notes + tunnel_notes + sensor_notes + target_notes
    gusts = f"{model.disturbance_std_nm:.3f} N m, {scenario.gust_time_constant_s:.2f} s{'' if math.isfinite(tau) else ' (assumed)'}"
    notes.append(f"yaw disturbance: constant {scenario.yaw_disturbance_nm:+.3f} N m, gusts {gusts}; {_WATER_NOTE}")
    notes.append(f"latencies (least recorder delays): transport {transport:.4f} s, compute {compute:.4f} s")
    return ReconstructedWorld(scenario, tunnel, sensors, model, tuple(notes), surge.get("prior"))
