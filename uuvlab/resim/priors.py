"""What the log cannot tell, stated: the surge speed prior of a reconstructed world (issue 23).

A real vehicle records no ground truth and often no DVL, yet the surge speed sets how fast
the vehicle closes on the axis, so a world at the wrong speed answers a gain what-if in the
wrong direction (paper-case-2 rebuilt at 0.33 m/s instead of 1.0 m/s predicted an improvement
for pid.kp=0.35 where the truth is twice as bad). ``surge_prior`` says where the speed comes from:

1. given by the user (``--surge-mps V`` or ``LO:HI``);
2. ground truth, only when asked (``use_ground_truth``): ``/sim/*`` is a simulator's, never a
   real vehicle's;
3. the walls: the sonar's lateral offset x moves as ``dx/dt = -u sin(alpha1) + c`` (no sway
   relative to the water; ``c`` a steady cross current), a least-squares fit of u over 1 s
   differences wherever alpha1 moves enough to tell;
4. the cruise thrust against the simulator's default BlueROV2 surge damping, +-50 %.

The prior is drawn in the ensemble and its ends are re-simulated (``uuvlab.resim.api``): where
the answer swings beyond the CLOSE bounds over the prior, the verdict cannot be CLOSE.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from uuvlab.logs.model import MissionLog
from uuvlab.onboard import PROBES
from uuvlab.sim.scenarios import Scenario
from uuvlab.sim.vehicle import VehicleParams

#: A wall-fitted speed is used when its 95 % half-width is within this share of the value. The fit
#: ignores sway, which biases it low in full dynamics: pool-case-1 gave 0.327 +-0.081 m/s (25 %) for a
#: true 0.48, a prior that left the truth out; paper-case-2 (no sway) gives 1.029 +-0.025 (2.4 %).
WALL_REL_CI = 0.15
#: The prior's least half-width around a wall-fitted speed (the fit ignores sway): a tenth.
WALL_MIN_SPREAD = 0.1
#: The half-width around a speed from the cruise thrust alone (nothing measured it).
THRUST_SPREAD = 0.5
_Z95 = 1.959963984540054


@dataclass(frozen=True)
class SurgePrior:
    """The surge speed of a reconstructed world: its value, the range drawn over, where it comes from.

    ``initial_mps``: the speed at the log's start (the walls show a vehicle already moving, else 0).
    ``observed``: measured (ground truth, or a user's single value) rather than inferred.
    """

    value_mps: float
    lo_mps: float
    hi_mps: float
    source: str
    initial_mps: float = 0.0
    observed: bool = False

    @property
    def spans(self) -> bool:
        """True when the range is not one value: the ensemble draws over it and its ends are re-simulated."""
        return self.hi_mps > self.lo_mps

    def describe(self) -> str:
        """One line for people."""
        rng = f" over [{self.lo_mps:.3f}, {self.hi_mps:.3f}]" if self.spans else ""
        return f"surge {self.value_mps:.3f} m/s{rng} ({self.source})"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {**asdict(self), "spans": self.spans}


def parse_surge(text: str | None) -> tuple[float, float] | None:
    """``--surge-mps``: ``V`` or ``LO:HI`` (m/s, > 0) as (lo, hi); None when not given. ``ValueError`` when bad."""
    if text is None:
        return None
    parts = [float(p) for p in str(text).split(":")]
    if len(parts) not in (1, 2) or not all(math.isfinite(p) and p > 0 for p in parts):
        raise ValueError(f"--surge-mps {text!r}: give a speed V or a range LO:HI in m/s, each > 0")
    lo, hi = parts[0], parts[-1]
    if hi < lo:
        raise ValueError(f"--surge-mps {text!r}: LO must not exceed HI")
    return lo, hi


def thrust_speed_mps(force_n: float, params: VehicleParams) -> float:
    """The steady surge speed at ``force_n`` with ``params``' surge damping: F = d_l u + d_q u^2."""
    a, b = params.quadratic_damping_surge, params.linear_damping_surge
    if force_n <= 0:
        return 0.0
    if a <= 0:
        return force_n / b if b > 0 else math.nan
    return (-b + math.sqrt(b * b + 4.0 * a * force_n)) / (2.0 * a)


def wall_speed_mps(log: MissionLog, t_max_s: float = math.inf) -> tuple[float, float] | None:
    """(u, 95 % half-width) from the walls (module docstring, 3.), over frames up to ``t_max_s``; None
    when too few frames read both walls or alpha1 hardly moved (the fit would be noise)."""
    plan = log.plan
    if len(plan) < 20:
        return None
    t = plan["t_s"].to_numpy(float)
    r = {p: plan[f"{p}_range_m"].to_numpy(float) for p in PROBES}
    a1 = np.radians(plan["alpha1_deg"].to_numpy(float))
    ok = np.isfinite(a1) & (t <= t_max_s)
    for p in PROBES:
        ok &= np.isfinite(r[p]) & (r[p] > 0)
    if ok.sum() < 20:
        return None
    t, a1 = t[ok], a1[ok]
    x = 0.25 * (r["bow_left"] + r["stern_left"] - r["bow_right"] - r["stern_right"])[ok] * np.cos(a1)
    lag = max(1, int(round(1.0 / max(float(np.median(np.diff(t))), 1e-3))))  # 1 s differences: noise / 10
    if len(t) <= lag + 10:
        return None
    dt = t[lag:] - t[:-lag]
    keep = dt > 0
    dxdt = (x[lag:] - x[:-lag])[keep] / dt[keep]
    s = -np.sin(0.5 * (a1[lag:] + a1[:-lag]))[keep]
    if float(np.std(s)) < math.sin(math.radians(1.0)):
        return None  # alpha1 within a degree: the speed does not show in the lateral motion
    design = np.column_stack([s, np.ones_like(s)])
    coef, *_ = np.linalg.lstsq(design, dxdt, rcond=None)
    resid = dxdt - design @ coef
    dof = max(len(s) - 2, 1)
    cov = float(resid @ resid) / dof * np.linalg.pinv(design.T @ design)
    # Overlapping differences are correlated over ``lag`` frames: the effective count is len / lag.
    half = _Z95 * math.sqrt(max(float(cov[0, 0]), 0.0) * lag)
    return float(coef[0]), half


def surge_prior(
    log: MissionLog,
    force_n: float,
    params: VehicleParams,
    given: tuple[float, float] | None = None,
    ground_truth_mps: tuple[float, float] | None = None,
) -> SurgePrior:
    """The surge prior of a reconstructed world (module docstring: given, ground truth, walls, thrust).

    ``ground_truth_mps``: (steady, initial) from ground truth when the caller was asked to read it.
    """
    if given is not None:
        lo, hi = given
        return SurgePrior(0.5 * (lo + hi), lo, hi, "given (--surge-mps)", 0.0, observed=lo == hi)
    if ground_truth_mps is not None:
        steady, initial = ground_truth_mps
        return SurgePrior(steady, steady, steady, "ground truth (--use-ground-truth)", initial, observed=True)
    walls = wall_speed_mps(log)
    if walls is not None and walls[0] > 0 and walls[1] <= WALL_REL_CI * walls[0]:
        u, half = walls
        half = max(half, WALL_MIN_SPREAD * u)
        t0 = float(log.plan["t_s"].min())
        early = wall_speed_mps(log, t0 + 5.0)
        moving = early is not None and early[0] > 0.8 * u  # already at speed when the log starts
        how = f"the walls: lateral motion against alpha1, {u:.3f} m/s, 95 % +-{walls[1]:.3f}; no DVL, no ground truth"
        return SurgePrior(u, max(u - half, 0.05), u + half, how, u if moving else 0.0)
    u = thrust_speed_mps(force_n, params)
    how = (
        f"the cruise thrust {force_n:g} N against the default BlueROV2 surge damping, +-{100 * THRUST_SPREAD:.0f} %: "
        "the walls do not show the speed and the log has no DVL or ground truth"
    )
    return SurgePrior(u, u * (1 - THRUST_SPREAD), u * (1 + THRUST_SPREAD), how, 0.0)


def surge_params(params: VehicleParams, force_n: float, speed_mps: float) -> VehicleParams:
    """``params`` with the surge damping that makes ``speed_mps`` the steady speed at ``force_n``:
    the quadratic term refitted (the linear one halved when it alone would exceed the force)."""
    if force_n <= 0 or speed_mps <= 0:
        return params
    lin = params.linear_damping_surge
    if lin * speed_mps >= force_n:
        lin = 0.5 * force_n / speed_mps
    return replace(params, linear_damping_surge=lin, quadratic_damping_surge=(force_n - lin * speed_mps) / speed_mps**2)


def with_surge(scenario: Scenario, speed_mps: float, initial_mps: float | None = None) -> Scenario:
    """``scenario`` at another surge speed: the surge damping refitted for its cruise thrust (full
    dynamics), the start speed scaled with it (a vehicle at speed stays at speed)."""
    if scenario.mode == "paper":
        return replace(scenario, paper_speed_mps=speed_mps)
    force = scenario.controller_config().cruise_surge_n
    start = scenario.initial_surge_mps if initial_mps is None else initial_mps
    if initial_mps is None and scenario.initial_surge_mps > 0:
        start = speed_mps
    return replace(scenario, vehicle=surge_params(scenario.vehicle, force, speed_mps), initial_surge_mps=start)
