"""Yaw model identification from a recorded log (issue 13; the yaw row of Eq. 8, DESIGN 5).

``M_psi r' = N + N_0 - N_r r - N_r|r| |r| r``: ``N`` is the yaw moment the thrusters
delivered (Eq. 10 of the recorded thrusts, else ``/heading/control``), ``N_0`` a
constant disturbance moment, ``r`` the yaw rate; the compass gives the heading.

Two traps shape the method (docs/identification.md). The thrust command is held between
compass readings, so every relation is written per interval, with the moment in force over
it (switching when the command was published, not at the reading's stamp). And the data
are closed-loop: the controller answers disturbances, so an equation-error fit on
differentiated compass noise is biased (it only starts the fits). An output-error fit over
short segments (``uuvlab.resim.yawfit``) gives the compass delay, the compass noise and the
gusts; a prediction-error fit in innovations form, with a disturbance state in the
predictor, then gives M_psi and the damping with 95 % intervals from its Jacobian.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from uuvlab.errors import UuvlabError
from uuvlab.logs.model import MissionLog
from uuvlab.onboard import AllocatorConfig, wrap180
from uuvlab.onboard.allocator import b_matrix

from .yawfit import (
    PEM_MAX_INTERVALS,
    OutputErrorFit,
    YawSeries,
    cut_segments,
    fit_output_error,
    fit_prediction_error,
    head,
    interval_fit,
    interval_rows,
    kalman_gains,
    simulate_heading,
)

Array = npt.NDArray[np.float64]

#: Length of one output-error segment, s: long enough that the heading carries the
#: inertia and damping, short enough that unmodelled gusts do not steer the fit.
SEGMENT_S = 0.5
_Z95 = 1.959963984540054
METHOD_OE = "output error over 0.5 s segments (multiple shooting, Gauss-Newton); CI: segment-clustered sandwich"
METHOD_PEM = (
    "prediction error, innovations form with a Gauss-Markov disturbance state (Gauss-Newton, started from the "
    "output-error fit); CI: s^2 (J'J)^-1 of the innovations (N_0: the output-error segments, clustered)"
)


class IdentificationError(UuvlabError, ValueError):
    """A log that cannot give a yaw model: names the log and what is missing."""

    def __init__(self, path: str, missing: str) -> None:
        self.path = path
        self.missing = missing
        super().__init__(f"{path}: cannot identify the yaw model: {missing}")


@dataclass(frozen=True)
class Estimate:
    """One identified parameter with its 95 % confidence interval."""

    value: float
    ci95_lo: float
    ci95_hi: float

    def to_dict(self) -> dict[str, Any]:
        """``{"value": v, "ci95": [lo, hi]}``."""
        return {"value": self.value, "ci95": [self.ci95_lo, self.ci95_hi]}


@dataclass(frozen=True)
class YawFit:
    """How well the model explains the log.

    ``one_step_heading_rms_deg``: heading one compass interval ahead, predicted from the
    two readings before it and the moment; ``free_run_heading_rms_deg``: the whole log
    simulated from its first readings with the recorded moments only; ``r_squared``: the
    share of the interval rate changes the model explains; ``yaw_rate_p95_dps``: the 95th
    and 99th percentiles of |yaw rate| over the compass intervals (the span the damping curve is valid over);
    ``heading_residual_std_deg``: the output-error residual's standard deviation (degrees of freedom
    of the segment starts and disturbances taken off), an estimate of the compass noise.
    """

    one_step_heading_rms_deg: float
    free_run_heading_rms_deg: float
    r_squared: float
    intervals_used: int
    segments_used: int
    yaw_rate_p95_dps: float
    yaw_rate_p99_dps: float
    heading_residual_std_deg: float


#: The estimates of the yaw row, in the order of ``YawModel.covariance``.
ESTIMATES = ("yaw_inertia_kgm2", "yaw_damping_linear", "yaw_damping_quadratic", "disturbance_moment_nm")


@dataclass(frozen=True)
class YawModel:
    """The identified yaw row of Eq. 8 (``yaw_inertia_kgm2`` is M_psi, added inertia included).

    ``disturbance_std_nm`` and ``disturbance_time_constant_s`` describe how the segments' own
    disturbance moments vary about the constant one (yaw gusts): their spread less what their
    estimation noise explains, and the correlation time from neighbouring segments (NaN when
    they are uncorrelated or anti-correlated).
    """

    yaw_inertia_kgm2: Estimate
    yaw_damping_linear: Estimate
    yaw_damping_quadratic: Estimate
    disturbance_moment_nm: Estimate
    compass_delay_s: Estimate
    fit: YawFit
    disturbance_std_nm: float
    disturbance_time_constant_s: float
    method: str
    moment_source: str
    log_path: str
    warnings: tuple[str, ...] = ()
    #: Covariance of (M_psi, N_r, N_r|r|, N_0), the intervals' source: N_r and N_r|r| are strongly
    #: anti-correlated, so joint draws (``draw_parameters``) keep the damping curve's spread honest.
    covariance: tuple[tuple[float, ...], ...] = ()

    def summary(self) -> str:
        """The identified values with their 95 % intervals in one line: the one summary shown everywhere
        (CLI, report, dashboard); the world's notes say what the simulation uses where it differs."""
        parts = []
        for name, label, unit in (
            ("yaw_inertia_kgm2", "M_psi", " kg m^2"),
            ("yaw_damping_linear", "N_r", ""),
            ("yaw_damping_quadratic", "N_r|r|", ""),
            ("disturbance_moment_nm", "N_0", " N m"),
        ):
            e = getattr(self, name)
            parts.append(f"{label} {e.value:.4g} [{e.ci95_lo:.4g}, {e.ci95_hi:.4g}]{unit}")
        return ", ".join(parts) + " (identified, 95 %)"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: every estimate as ``{"value", "ci95"}``, the fit, the method."""
        out: dict[str, Any] = {name: getattr(self, name).to_dict() for name in (*ESTIMATES, "compass_delay_s")}
        out.update(fit=asdict(self.fit), disturbance_std_nm=self.disturbance_std_nm, method=self.method)
        out.update(disturbance_time_constant_s=self.disturbance_time_constant_s, moment_source=self.moment_source)
        out.update(log_path=self.log_path, warnings=list(self.warnings))
        out["covariance"] = [list(row) for row in self.covariance]
        out["summary"] = self.summary()
        return out


def damping_moment_nm(model: YawModel, r_rad_s: Any) -> Any:
    """The damping moment ``N_r r + N_r|r| |r| r`` (N·m) of a model at yaw rates in rad/s."""
    r = np.asarray(r_rad_s, dtype=float)
    out = model.yaw_damping_linear.value * r + model.yaw_damping_quadratic.value * np.abs(r) * r
    return float(out) if out.ndim == 0 else out


def draw_parameters(model: YawModel, rng: np.random.Generator) -> tuple[float, float, float, float]:
    """(M_psi, N_r, N_r|r|, N_0) drawn jointly from the model's normal law (its covariance).

    Draws with M_psi <= 0 or a damping curve below zero over the rates the run saw are drawn again
    (at most 100 times, then the identified values).
    """
    mean = np.array([getattr(model, name).value for name in ESTIMATES])
    cov = np.array(model.covariance, dtype=float) if model.covariance else np.zeros((4, 4))
    r = np.linspace(0.0, math.radians(max(model.fit.yaw_rate_p99_dps, 1.0)), 20)
    for _ in range(100):
        m, nr, nrr, d = rng.multivariate_normal(mean, cov, method="svd")
        if m > 0 and np.all(nr * r + nrr * r * r >= 0):
            return float(m), float(nr), float(nrr), float(d)
    return float(mean[0]), float(mean[1]), float(mean[2]), float(mean[3])


# --- the series: heading, and the moment in force over each compass interval ----------


def unwrap_heading_rad(heading_deg: Array) -> Array:
    """Compass headings as one continuous angle (rad): every step taken the short way round."""
    steps = [wrap180(float(b) - float(a)) for a, b in zip(heading_deg[:-1], heading_deg[1:], strict=True)]
    deg = float(heading_deg[0]) + np.concatenate(([0.0], np.cumsum(steps)))
    return np.radians(deg)


def series_from_moments(
    t_s: Array, heading_deg: Array, apply_s: Array, moment_nm: Array, *, compass_delay_s: float = 0.0
) -> YawSeries:
    """Build the interval series from compass readings and moment commands (each applied from ``apply_s``).

    A compass delay moves the commands later on the compass's clock (the reading at t shows the
    heading of t - delay). Only the last command published within an interval switches it.
    """
    order = np.argsort(apply_s, kind="stable")
    app = np.asarray(apply_s, dtype=float)[order] + compass_delay_s
    mom = np.asarray(moment_nm, dtype=float)[order]
    t = np.asarray(t_s, dtype=float)
    i0 = np.searchsorted(app, t[:-1], side="right") - 1
    i1 = np.searchsorted(app, t[1:], side="left") - 1
    n0 = np.where(i0 >= 0, mom[np.clip(i0, 0, None)], np.nan)
    n1 = np.where(i1 >= 0, mom[np.clip(i1, 0, None)], np.nan)
    switch = np.where(i1 > i0, app[np.clip(i1, 0, None)] - t[:-1], 0.0)
    n0 = np.where(i1 > i0, n0, n1)
    h = np.diff(t)
    med = float(np.median(h)) if len(h) else 0.0
    usable = np.isfinite(n1) & (h > 0.2 * med) & (h < 3.0 * med) & np.isfinite(np.diff(heading_deg))
    usable &= np.isfinite(n0) | (switch <= 0.0)
    n0 = np.where(np.isfinite(n0), n0, n1)
    return YawSeries(t, unwrap_heading_rad(np.asarray(heading_deg, float)), n0, n1, switch, usable)


def _moments(log: MissionLog) -> tuple[Array, Array, Array, str]:
    """(stamp s, latency s, yaw moment N·m, source) of every command the log recorded."""
    thr, ctl = log.thrusters, log.control
    if len(thr):
        cfg = log.controller_config()
        row = b_matrix(cfg.allocator if cfg is not None else AllocatorConfig())[2]
        cols = ("t1_n", "t2_n", "t3_n", "t4_n")
        n = sum(row[k] * thr[c].to_numpy(float) for k, c in enumerate(cols))
        tab, source = thr, "thrusts through Eq. 10 (/thrusters/command)"
    elif len(ctl):
        n = ctl["yaw_moment_nm"].to_numpy(float)
        tab, source = ctl, "/heading/control yaw_moment_nm"
    else:
        raise IdentificationError(log.meta.path, "no yaw moment (neither /thrusters/command nor /heading/control)")
    lat = (tab["log_time_ns"].to_numpy(np.int64) - tab["stamp_ns"].to_numpy(np.int64)) / 1e9
    return tab["t_s"].to_numpy(float), lat, np.asarray(n, float), source


def log_series(log: MissionLog, compass_delay_s: float = 0.0) -> tuple[YawSeries, str]:
    """The interval series of a log: commands applied at their stamp plus the least publish latency.

    The least latency is the node's own (recorder jitter only adds to it).
    """
    hd = log.heading
    if len(hd) < 20:
        raise IdentificationError(log.meta.path, f"too few compass readings ({len(hd)}; at least 20 needed)")
    stamp_s, lat, n, source = _moments(log)
    ok = np.isfinite(lat) & (lat >= 0)
    latency = float(np.min(lat[ok])) if ok.any() else 0.0
    hd = hd.sort_values("stamp_ns", kind="stable")
    t = hd["t_s"].to_numpy(float)
    heading = hd["heading_deg"].to_numpy(float)
    keep = np.isfinite(heading)
    series = series_from_moments(t[keep], heading[keep], stamp_s + latency, n, compass_delay_s=compass_delay_s)
    if int(series.usable.sum()) < 10:
        raise IdentificationError(log.meta.path, "fewer than 10 compass intervals with a known yaw moment")
    return series, source


def _one_step(s: YawSeries, theta: Array) -> tuple[float, float]:
    """(one-step heading RMS in deg, R^2 of the interval rate changes) of a model."""
    dw, x, h = interval_rows(s)
    m, nr, nrr, d = theta
    pred = x @ np.array([1.0 / m, d / m, nr / m, nrr / m])
    resid = dw - pred
    spread = float(np.sum((dw - dw.mean()) ** 2))
    r2 = 1.0 - float(resid @ resid) / spread if spread > 0 else math.nan
    # A rate-change error over interval k moves the heading at its end by h_k times it.
    return math.degrees(float(np.sqrt(np.mean((resid * h) ** 2)))), r2


def _free_run_rms_deg(s: YawSeries, theta: Array) -> float:
    """Heading RMS (deg) of the longest usable stretch simulated from its first two readings."""
    best, k, n = (0, 0), 0, len(s.usable)
    while k < n:
        end = k
        while end < n and s.usable[end]:
            end += 1
        if end - k > best[1] - best[0]:
            best = (k, end)
        k = end + 1
    a, b = best
    part = YawSeries(
        s.t_s[a : b + 1], s.psi_rad[a : b + 1], s.n_before_nm[a:b], s.n_after_nm[a:b], s.switch_s[a:b], s.usable[a:b]
    )
    seg = cut_segments(part, b - a)
    with np.errstate(all="ignore"):  # an unstable model's free run is reported as inf, not warned about
        sim = simulate_heading(seg, theta[None, :3], theta[None, 3:], seg.psi[None, :, 0], seg.rate0[None, :])[0]
    return math.degrees(float(np.sqrt(np.mean((sim - seg.psi) ** 2))))


# --- the entry point ----------------------------------------------------------------------


def identify_yaw(log: MissionLog, *, compass_delay_s: float | None = None) -> YawModel:
    """Identify the yaw row of Eq. 8 from a log's compass and yaw moments, with 95 % intervals.

    ``compass_delay_s`` states the compass delay (the reading at t shows the heading of t - delay);
    None fits it over [0, one compass interval] by the output-error cost. Raises
    ``IdentificationError`` when the log has no usable compass or yaw moment.
    """
    series, source = log_series(log, 0.0)
    h_med = float(np.median(np.diff(series.t_s)))
    length = max(8, int(round(SEGMENT_S / h_med)))
    if compass_delay_s is None:
        grid = np.linspace(0.0, h_med, 5)
        fits = [_fit_at(log, float(dl), length) for dl in grid]
        best = int(np.argmin([f[1].sse for f in fits]))
        delay = _delay_estimate(grid, np.array([f[1].sse for f in fits]), best, fits[best][1])
        series, fit = fits[best]
        if delay.value != grid[best]:
            # The parabola's vertex is kept only when its fit is better than the best grid point's.
            cand = _fit_at(log, delay.value, length)
            series, fit = cand if cand[1].sse < fit.sse else (series, fit)
            if fit is not cand[1]:
                delay = Estimate(float(grid[best]), delay.ci95_lo, delay.ci95_hi)
    else:
        series, fit = _fit_at(log, compass_delay_s, length)
        delay = Estimate(compass_delay_s, compass_delay_s, compass_delay_s)
    g_std, g_tau = _gust_stats(fit, length * h_med)
    resid_deg = math.degrees(math.sqrt(fit.sse / max(fit.dof, 1)))
    theta, cov, method = _refine(series, fit, h_med, g_std, g_tau, resid_deg)
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    est = [Estimate(float(v), float(v - _Z95 * e), float(v + _Z95 * e)) for v, e in zip(theta, sd, strict=True)]
    one_step, r2 = _one_step(series, theta)
    rates = np.abs(np.diff(series.psi_rad) / np.diff(series.t_s))[series.usable]
    stats = YawFit(
        one_step_heading_rms_deg=one_step,
        free_run_heading_rms_deg=_free_run_rms_deg(series, theta),
        r_squared=r2,
        intervals_used=int(series.usable.sum()),
        segments_used=len(fit.segment_dist_nm),
        yaw_rate_p95_dps=math.degrees(float(np.percentile(rates, 95))),
        yaw_rate_p99_dps=math.degrees(float(np.percentile(rates, 99))),
        heading_residual_std_deg=resid_deg,
    )
    warn = _warnings(est[0], stats)
    covariance = tuple(tuple(float(x) for x in row) for row in cov)
    return YawModel(
        est[0], est[1], est[2], est[3], delay, stats, g_std, g_tau, method, source, log.meta.path, warn, covariance
    )


def _warnings(m: Estimate, fit: YawFit) -> tuple[str, ...]:
    """Plain sentences when the log did not excite the yaw enough to trust the model."""
    out = []
    spread = (m.ci95_hi - m.ci95_lo) / 2.0 / m.value if m.value > 0 else math.inf
    if spread > 0.25:
        out.append(
            f"M_psi is poorly determined (95 % interval +-{100 * spread:.0f} %): the moments barely moved the yaw"
        )
    if fit.yaw_rate_p99_dps < 2.0:
        out.append(
            f"the run saw yaw rates up to {fit.yaw_rate_p99_dps:.2f} deg/s only: the damping is not identifiable"
        )
    if not fit.r_squared > 0.3:
        out.append(f"the model explains {100 * max(fit.r_squared, 0.0):.0f} % of the interval rate changes only")
    return tuple(out)


def _refine(
    series: YawSeries, fit: OutputErrorFit, h_s: float, g_std: float, g_tau: float, resid_deg: float
) -> tuple[Array, Array, str]:
    """(M, N_r, N_rr, N_0), their covariance and the method: the prediction-error fit from the output-error one.

    Without compass noise or gusts the output-error fit is exact (nothing for the controller to
    correlate) and is kept; otherwise the prediction-error fit starts from it, with the gains of a
    steady-state filter for the gusts and noise the segments showed. N_0 stays the segments' mean.
    """
    if resid_deg < 0.01 and g_std < 0.01:
        return fit.theta, fit.cov, METHOD_OE
    q = 2.0 * g_std**2 / (g_tau if math.isfinite(g_tau) else 1.0)
    gains = kalman_gains(float(fit.theta[0]), h_s, max(q, 1e-6), math.radians(max(resid_deg, 0.01)) ** 2)
    decay = math.exp(-h_s / g_tau) if math.isfinite(g_tau) else 1.0
    pem = fit_prediction_error(
        series, np.concatenate([fit.theta[:3], gains]), decay=decay, offset_nm=float(fit.theta[3]) * (decay < 1.0)
    )
    if not np.all(np.isfinite(pem.cov)):
        return fit.theta, fit.cov, METHOD_OE
    cov = np.zeros((4, 4))
    cov[:3, :3], cov[3, 3] = pem.cov[:3, :3], fit.cov[3, 3]
    return np.append(pem.theta[:3], fit.theta[3]), cov, METHOD_PEM


def _gust_stats(fit: OutputErrorFit, segment_s: float) -> tuple[float, float]:
    """(std N·m, correlation time s) of the segment disturbances about their mean (see ``YawModel``)."""
    d = fit.segment_dist_nm
    if len(d) < 3:
        return 0.0, math.nan
    std = math.sqrt(max(float(np.var(d, ddof=1)) - float(np.mean(fit.segment_dist_var)), 0.0))
    c = d - d.mean()
    rho = float(c[:-1] @ c[1:]) / float(c @ c) if float(c @ c) > 0 else 0.0
    return std, (-segment_s / math.log(rho) if 0.0 < rho < 1.0 else math.nan)


def _fit_at(log: MissionLog, delay_s: float, length: int) -> tuple[YawSeries, OutputErrorFit]:
    """The output-error fit with the compass delay fixed."""
    series, _source = log_series(log, delay_s)
    series = head(series, PEM_MAX_INTERVALS)
    try:
        seg = cut_segments(series, length)
    except ValueError as err:
        raise IdentificationError(log.meta.path, f"no {length} consecutive compass intervals with a moment") from err
    return series, fit_output_error(seg, interval_fit(series), local_dist=True)


def _delay_estimate(grid: Array, sse: Array, best: int, fit: OutputErrorFit) -> Estimate:
    """The delay at the cost's minimum (a parabola through the best grid point and its neighbours).

    Its interval comes from the parabola's curvature: var = 2 s^2 / (d^2 SSE / d delay^2).
    """
    lo = min(max(best - 1, 0), len(grid) - 3)
    a, b, _c = np.polyfit(grid[lo : lo + 3], sse[lo : lo + 3], 2)
    if not a > 0:
        return Estimate(float(grid[best]), float(grid[0]), float(grid[-1]))
    value = float(np.clip(-b / (2 * a), grid[0], grid[-1]))
    half = _Z95 * math.sqrt(2.0 * fit.sse / max(fit.dof, 1) / (2 * a))
    return Estimate(value, max(value - half, 0.0), value + half)
