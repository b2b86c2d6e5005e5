"""Is the identified yaw model worth re-simulating with? Its validation (issue 23).

A baseline that matches the recording proves little when the heading barely moved (any world
"matches" a constant heading: a Gazebo bag circling at constant heading got CLOSE with M_psi
4.9e-06 kg m^2). So the model is judged on its own, before any what-if:

- **plausibility**: M_psi positive, its 95 % interval not reaching zero, its half-width within
  ``MAX_REL_HALF_WIDTH`` of the value;
- **excitation**: the heading rate's spread (1 s differences, about their mean) against what the
  compass noise alone gives to such differences (sqrt(2) sigma / 1 s): at least ``MIN_EXCITATION``;
- **held-out fit**: the model identified on the first four fifths of the log predicts the last
  fifth's heading one compass interval ahead (its steady-state filter, as in the prediction-error
  fit); fit % = 100 (1 - |y - y_hat| / |y - mean(y)|), the System Identification convention.

``identifiable`` is False when plausibility or excitation fails: such a vehicle is refused, with
the reasons, rather than answered with numbers.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from uuvlab.logs.model import MissionLog

from .identify import IdentificationError, YawModel, identify_yaw, log_series
from .yawfit import kalman_gains, predict_innovations

#: M_psi's 95 % half-width above this share of its value: not determined.
MAX_REL_HALF_WIDTH = 0.5
#: The heading rate's spread must be this many times what the compass noise alone gives: a pool run with
#: a 1 deg compass gives 2.1x (and identifies), the ArduSub small.BIN 1.1x (M_psi interval [-731, 805]).
MIN_EXCITATION = 1.5
#: A held-out fit below this (%) cannot be CLOSE, unless what the model misses is the compass noise
#: (its one-step error within NOISE_LIMITED times the noise: a settled run's heading varies little
#: more than its noise, so its fit % is low however good the model).
CLOSE_FIT_PCT, NOISE_LIMITED = 80.0, 1.5
#: The compass noise floor (deg): a noiseless simulated compass still rounds.
_NOISE_FLOOR_DEG = 0.01
#: The share of the log held out.
HOLDOUT = 0.2


@dataclass(frozen=True)
class ModelValidation:
    """The identified model's own credibility (module docstring); ``problems`` in plain sentences."""

    holdout_fit_pct: float
    holdout_s: float
    holdout_error_rms_deg: float
    compass_noise_deg: float
    heading_rate_std_dps: float
    noise_rate_std_dps: float
    excitation_ratio: float
    inertia_rel_half_width: float
    identifiable: bool
    problems: tuple[str, ...] = ()

    @property
    def fits_close(self) -> bool:
        """True when the model may support a CLOSE verdict: identifiable, and a held-out fit >= CLOSE_FIT_PCT
        or a one-step error within NOISE_LIMITED times the compass noise."""
        noise_limited = self.holdout_error_rms_deg <= NOISE_LIMITED * max(self.compass_noise_deg, _NOISE_FLOOR_DEG)
        return self.identifiable and (self.holdout_fit_pct >= CLOSE_FIT_PCT or noise_limited)

    def describe(self) -> str:
        """One line for people."""
        return (
            f"held-out fit {self.holdout_fit_pct:.1f} % (last {self.holdout_s:.0f} s, model from the rest; one-step "
            f"error {self.holdout_error_rms_deg:.3f} deg against {self.compass_noise_deg:.3f} deg compass noise), "
            f"excitation {self.excitation_ratio:.1f}x compass noise, M_psi +-{100 * self.inertia_rel_half_width:.0f} %"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (NaN as None)."""
        out = asdict(self)
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in out.items()}


def fit_pct(y: np.ndarray[Any, Any], y_hat: np.ndarray[Any, Any]) -> float:
    """100 (1 - |y - y_hat| / |y - mean(y)|) over the finite pairs; NaN when y does not vary."""
    ok = np.isfinite(y) & np.isfinite(y_hat)
    y, y_hat = y[ok], y_hat[ok]
    spread = float(np.linalg.norm(y - y.mean())) if len(y) else 0.0
    if spread <= 0:
        return math.nan
    return 100.0 * (1.0 - float(np.linalg.norm(y - y_hat)) / spread)


def _excitation(log: MissionLog, noise_deg: float) -> tuple[float, float]:
    """(heading-rate std, what the noise alone gives), deg/s, from 1 s differences of the unwrapped heading."""
    hd = log.heading.sort_values("stamp_ns", kind="stable")
    t = hd["t_s"].to_numpy(float)
    psi = np.degrees(np.unwrap(np.radians(hd["heading_deg"].to_numpy(float))))
    ok = np.isfinite(psi)
    t, psi = t[ok], psi[ok]
    if len(t) < 3:
        return 0.0, math.inf
    lag = max(1, int(round(1.0 / max(float(np.median(np.diff(t))), 1e-3))))
    dt = t[lag:] - t[:-lag]
    keep = dt > 0
    rate = (psi[lag:] - psi[:-lag])[keep] / dt[keep]
    noise = math.sqrt(2.0) * max(noise_deg, _NOISE_FLOOR_DEG) / (float(np.median(dt[keep])) if keep.any() else 1.0)
    return (float(np.std(rate)) if len(rate) > 1 else 0.0), noise


def _truncated(log: MissionLog, t_cut_s: float) -> MissionLog:
    """The log's compass and commands up to ``t_cut_s`` (what the held-out model is identified from)."""
    return log.with_tables(
        heading=log.heading[log.heading["t_s"] <= t_cut_s],
        control=log.control[log.control["t_s"] <= t_cut_s],
        thrusters=log.thrusters[log.thrusters["t_s"] <= t_cut_s],
    )


def holdout_fit(log: MissionLog, model: YawModel) -> tuple[float, float, float]:
    """(fit %, held-out seconds, one-step error RMS deg): the model of the first four fifths predicting
    the last fifth one compass interval ahead."""
    t = log.heading["t_s"].to_numpy(float)
    t0, t1 = float(np.min(t)), float(np.max(t))
    cut = t1 - HOLDOUT * (t1 - t0)
    try:
        early = identify_yaw(_truncated(log, cut), compass_delay_s=model.compass_delay_s.value)
        series, _source = log_series(log, model.compass_delay_s.value)
    except IdentificationError:
        return math.nan, t1 - cut, math.nan
    m = early.yaw_inertia_kgm2.value
    if not m > 0:
        return math.nan, t1 - cut, math.nan
    h = float(np.median(np.diff(series.t_s)))
    noise_rad = math.radians(max(early.fit.heading_residual_std_deg, _NOISE_FLOOR_DEG))
    tau = early.disturbance_time_constant_s
    q = 2.0 * early.disturbance_std_nm**2 / (tau if math.isfinite(tau) else 1.0)
    gains = kalman_gains(m, h, max(q, 1e-6), noise_rad**2)
    th = np.array([[m, early.yaw_damping_linear.value, early.yaw_damping_quadratic.value, *gains]])
    decay = math.exp(-h / tau) if math.isfinite(tau) else 1.0
    with np.errstate(all="ignore"):  # an unstable early model predicts inf: its fit is -inf, said as such
        e = predict_innovations(series, th, decay, early.disturbance_moment_nm.value * (decay < 1.0))[0]
    late = series.t_s >= cut
    y = series.psi_rad[late]
    err = e[late][np.isfinite(e[late])]
    rms = math.degrees(float(np.sqrt(np.mean(err**2)))) if len(err) else math.nan
    return fit_pct(y, y - e[late]), t1 - cut, rms


def validate(log: MissionLog, model: YawModel) -> ModelValidation:
    """The model's plausibility, the log's excitation and the held-out fit (module docstring)."""
    m = model.yaw_inertia_kgm2
    problems: list[str] = []
    rel = (m.ci95_hi - m.ci95_lo) / 2.0 / m.value if m.value > 0 else math.inf
    if not m.value > 0:
        problems.append(f"M_psi {m.value:.3g} kg m^2 is not a positive inertia")
    elif not m.ci95_lo > 0:
        problems.append(
            f"M_psi's 95 % interval [{m.ci95_lo:.4g}, {m.ci95_hi:.4g}] kg m^2 includes zero or negative inertia"
        )
    elif rel > MAX_REL_HALF_WIDTH:
        problems.append(f"M_psi {m.value:.4g} kg m^2 is not determined (95 % interval +-{100 * rel:.0f} %)")
    noise_deg = model.fit.heading_residual_std_deg
    spread, noise = _excitation(log, noise_deg)
    ratio = spread / noise if noise > 0 else math.inf
    if not ratio >= MIN_EXCITATION:
        problems.append(
            f"too little excitation: the heading rate varies by {spread:.3f} deg/s (std), against {noise:.3f} deg/s "
            f"the compass noise alone gives (needs {MIN_EXCITATION:g}x): the heading barely moved"
        )
    fit, held, rms = holdout_fit(log, model) if not problems else (math.nan, 0.0, math.nan)
    return ModelValidation(fit, held, rms, noise_deg, spread, noise, ratio, rel, not problems, tuple(problems))
