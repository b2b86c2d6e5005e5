"""The numerical fits behind ``uuvlab.resim.identify`` (issue 13): the yaw row of Eq. 8 fitted to
a compass series with the moment held over each interval.

- ``interval_fit``: equation-error least squares of the exact interval relation (a start only).
- ``fit_output_error``: output error over short segments, each with its own start and
  disturbance moment (multiple shooting); segment-clustered sandwich covariance. It gives the
  compass noise (its residual) and the gust level (the segments' disturbances).
- ``fit_prediction_error``: the prediction-error method in innovations form, a Gauss-Markov
  disturbance state in the predictor with its gains fitted too (the direct closed-loop PEM:
  consistent although the controller correlates the moment with the disturbance, because
  the predictor only uses past readings); covariance s^2 (J'J)^-1 of white innovations.

Both fits take their steps through one Levenberg-Marquardt damping schedule (``levenberg_marquardt``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
import numpy.typing as npt

from . import yawkernel as K

Array = npt.NDArray[np.float64]

P = TypeVar("P")
F = TypeVar("F")


def levenberg_marquardt(
    propose: Callable[[P, F, float], P],
    evaluate: Callable[[P], tuple[float, F]],
    params: P, fit: F, sse: float, rtol: float, iterations: int,
) -> tuple[P, F, float]:  # fmt: skip
    """The damping schedule both fits share: ``propose(params, fit, lam)`` a step, ``evaluate`` its
    (sse, fit); a step is taken when it lowers the sse (lam / 10), refused otherwise (lam x 10);
    stops on a relative gain under ``rtol``, lam above 1e8, or after ``iterations``."""
    lam = 1e-3
    for _ in range(iterations):
        cand = propose(params, fit, lam)
        sse2, fit2 = evaluate(cand)
        if sse2 < sse:
            done = sse - sse2 < rtol * sse
            params, fit, sse, lam = cand, fit2, sse2, max(lam / 10.0, 1e-9)
            if done:
                break
        else:
            lam *= 10.0
            if lam > 1e8:
                break
    return params, fit, sse


#: RK4 steps per compass interval in the simulated heading.
_SUBSTEPS = 4


@dataclass(frozen=True)
class YawSeries:
    """Compass readings and the moment held over each interval between them.

    Interval ``k`` runs from ``t_s[k]`` to ``t_s[k+1]``; ``n_before_nm[k]`` is in force at
    its start and ``n_after_nm[k]`` from ``switch_s[k]`` (seconds into the interval) on.
    ``usable[k]`` is False where the moment is unknown or the interval is a time gap.
    """

    t_s: Array
    psi_rad: Array
    n_before_nm: Array
    n_after_nm: Array
    switch_s: Array
    usable: npt.NDArray[np.bool_]


# --- simulation of the heading over segments -------------------------------------------


@dataclass(frozen=True)
class Segments:
    """Equal-length stretches of usable intervals: (nseg, S) interval data, (nseg, S+1) headings."""

    h: Array
    switch: Array
    n0: Array
    n1: Array
    psi: Array
    rate0: Array


def cut_segments(s: YawSeries, length: int) -> Segments:
    """Cut the usable intervals into segments of ``length`` consecutive intervals (the rest is dropped)."""
    starts: list[int] = []
    k, n = 0, len(s.usable)
    while k < n:
        if not s.usable[k]:
            k += 1
            continue
        end = k
        while end < n and s.usable[end]:
            end += 1
        starts.extend(range(k, end - length + 1, length))
        k = end
    if not starts:
        raise ValueError("no stretch of usable intervals is long enough")
    idx = np.asarray(starts)[:, None] + np.arange(length)[None, :]
    h = np.diff(s.t_s)[idx]
    psi = s.psi_rad[np.concatenate([idx, idx[:, -1:] + 1], axis=1)]
    rate0 = (psi[:, 1] - psi[:, 0]) / h[:, 0]
    return Segments(h, s.switch_s[idx], s.n_before_nm[idx], s.n_after_nm[idx], psi, rate0)


def simulate_heading(seg: Segments, theta: Array, dist: Array, psi0: Array, r0: Array) -> Array:
    """Headings (P, nseg, S+1) for P parameter sets: ``theta`` (P, 3) = (M, N_r, N_rr); the disturbance
    moment ``dist`` and the starts ``psi0``, ``r0`` are (P, nseg). Compiled (``yawkernel``): the loop
    over RK4 steps was nine tenths of an identification in numpy."""
    p_count, nseg = theta.shape[0], seg.h.shape[0]

    def full(a: Array) -> Array:
        return np.ascontiguousarray(np.broadcast_to(np.asarray(a, dtype=float), (p_count, nseg)))

    h, sw, n0, n1 = (np.ascontiguousarray(a, dtype=float) for a in (seg.h, seg.switch, seg.n0, seg.n1))
    out: Array = K.simulate_segments(
        h, sw, n0, n1, np.ascontiguousarray(theta, dtype=float), full(dist), full(psi0), full(r0), _SUBSTEPS
    )
    return out


@dataclass(frozen=True)
class OutputErrorFit:
    """theta = (M, N_r, N_rr, N_0) with its covariance; per segment the disturbance and its variance."""

    theta: Array
    cov: Array
    sse: float
    dof: int
    segment_dist_nm: Array
    segment_dist_var: Array


@dataclass
class _State:
    theta: Array  # (M, N_r, N_rr)
    dist: Array  # (nseg,)
    psi0: Array
    r0: Array


def _sensitivities(seg: Segments, st: _State) -> tuple[Array, Array]:
    """Residuals (nseg, W) and their sensitivities (nseg, W, 5) to M, N_r, N_rr, the disturbance and r0.

    Forward differences in one batched run; a segment's heading depends only on its own start and
    disturbance, so moving them all at once gives every segment's own sensitivity.
    """
    steps = 1e-6 * np.maximum(np.abs(st.theta), 0.05)
    dd = 1e-6 * max(float(np.max(np.abs(st.dist))), 0.05)
    dr = 1e-6 * max(float(np.max(np.abs(st.r0))), 0.05)
    thetas = np.vstack([st.theta, st.theta + np.diag(steps), st.theta, st.theta])
    dists = np.vstack([np.tile(st.dist, (4, 1)), st.dist + dd, st.dist])
    r0s = np.vstack([np.tile(st.r0, (5, 1)), st.r0 + dr])
    with np.errstate(all="ignore"):  # a runaway trial step is rejected by its non-finite cost
        sims = simulate_heading(seg, thetas, dists, np.tile(st.psi0, (6, 1)), r0s)
        base = sims[0]
        sens = np.stack([(sims[1 + i] - base) / w for i, w in enumerate((*steps, dd, dr))], axis=-1)
    return seg.psi - base, sens


def _reduced(e: Array, sens: Array, local_dist: bool) -> tuple[Array, Array, Array, Array, Array, Array]:
    """The segment starts (and disturbances) projected out of the Gauss-Newton system.

    Returns (H, gradient, scores per segment, (B'B)^-1, B'A, B'e), A being the sensitivities to the
    shared parameters and B those to a segment's own.
    """
    ones = np.ones(e.shape + (1,))
    if local_dist:
        a, b = sens[..., :3], np.concatenate([ones, sens[..., 4:5], sens[..., 3:4]], axis=-1)
    else:
        a, b = sens[..., :4], np.concatenate([ones, sens[..., 4:5]], axis=-1)
    inv = np.linalg.inv(np.einsum("swl,swm->slm", b, b))
    bta, bte = np.einsum("swl,swg->slg", b, a), np.einsum("swl,sw->sl", b, e)
    a_t = a - np.einsum("swl,slm,smg->swg", b, inv, bta)
    e_t = e - np.einsum("swl,slm,sm->sw", b, inv, bte)
    scores = np.einsum("swg,sw->sg", a_t, e_t)
    return np.einsum("swg,swh->gh", a_t, a_t), scores.sum(axis=0), scores, inv, bta, bte


def fit_output_error(seg: Segments, theta0: Array, *, local_dist: bool, iterations: int = 40) -> OutputErrorFit:
    """Levenberg-Marquardt on the segments' heading residuals; the covariance clustered by segment."""
    nseg = seg.psi.shape[0]
    d0 = float(theta0[3]) if np.isfinite(theta0[3]) else 0.0
    st = _State(theta0[:3].astype(float), np.full(nseg, d0), seg.psi[:, 0].copy(), seg.rate0.copy())
    e, sens = _sensitivities(seg, st)
    if not np.all(np.isfinite(sens)):
        # A start whose damping makes the simulated rate run away: start from inertia alone.
        st.theta = np.array([max(st.theta[0], 0.05), 0.0, 0.0])
        e, sens = _sensitivities(seg, st)

    def propose(st: _State, fit: tuple[Array, Array], lam: float) -> _State:
        e, sens = fit
        hess, grad, _scores, inv, bta, bte = _reduced(e, sens, local_dist)
        dg = np.linalg.solve(hess + lam * np.diag(np.diag(hess) + 1e-12), grad)
        dl = np.einsum("slm,sm->sl", inv, bte - bta @ dg)
        return _State(
            st.theta + dg[:3], st.dist + (dl[:, 2] if local_dist else dg[3]), st.psi0 + dl[:, 0], st.r0 + dl[:, 1]
        )

    def evaluate(cand: _State) -> tuple[float, tuple[Array, Array]]:
        if not cand.theta[0] > 0:
            return math.inf, (e, sens)
        e2, sens2 = _sensitivities(seg, cand)
        return (float(np.sum(e2 * e2)) if np.all(np.isfinite(sens2)) else math.inf), (e2, sens2)

    st, (e, sens), sse = levenberg_marquardt(propose, evaluate, st, (e, sens), float(np.sum(e * e)), 1e-10, iterations)
    return _covariance(seg, st, e, sens, sse, local_dist)


def _covariance(seg: Segments, st: _State, e: Array, sens: Array, sse: float, local_dist: bool) -> OutputErrorFit:
    """The sandwich covariance of the shared parameters with the segments as independent clusters."""
    hess, _grad, scores, inv, _bta, _bte = _reduced(e, sens, local_dist)
    nseg, width = e.shape
    bread = np.linalg.pinv(hess)
    cov = bread @ (scores.T @ scores) @ bread * (nseg / max(nseg - 1, 1))
    dof = nseg * width - len(hess) - nseg * inv.shape[1]
    s2 = sse / max(dof, 1)
    if local_dist:
        dist = st.dist
        d_var = s2 * inv[:, 2, 2]
        # The constant disturbance is the segments' mean; its variance from their spread, widened by
        # their correlation (gusts outlast a segment): the AR(1) factor (1 + rho) / (1 - rho).
        c = dist - dist.mean()
        rho = min(max(float(c[:-1] @ c[1:]) / float(c @ c), 0.0), 0.95) if nseg > 2 and float(c @ c) > 0 else 0.0
        mean_var = float(np.var(dist, ddof=1)) / nseg * (1 + rho) / (1 - rho) if nseg > 1 else math.inf
        full = np.zeros((4, 4))
        full[:3, :3], full[3, 3] = cov, mean_var
        theta = np.append(st.theta, float(np.mean(dist)))
    else:
        dist, d_var, full, theta = st.dist, np.full(nseg, cov[3, 3]), cov, np.append(st.theta, st.dist[0])
    return OutputErrorFit(theta, full, sse, dof, dist, d_var)


# --- the interval (equation-error) relation: starting point, one-step error, R^2 ---------


def interval_rows(s: YawSeries) -> tuple[Array, Array, Array]:
    """Per pair of usable intervals (k-1, k): the rate change, the regressors and h_k.

    With w the mean rate over an interval (from the compass) and a(t) the acceleration,
    ``w_k - w_{k-1} = (1/h_{k-1}) int t a_{k-1}(t) dt + (1/h_k) int (h_k - t) a_k(t) dt`` exactly
    (t from each interval's start). The moment is held in two pieces (switching at s when the
    command was published), so it enters with those two weights; the constant moment with h/2 per
    interval, the damping likewise at the rate where those weights centre.
    """
    h, sw = np.diff(s.t_s), s.switch_s
    w = np.diff(s.psi_rad) / h
    late = (s.n_before_nm * sw**2 + s.n_after_nm * (h**2 - sw**2)) / (2.0 * h)
    early = (s.n_before_nm * (h * sw - sw**2 / 2.0) + s.n_after_nm * (h - sw) ** 2 / 2.0) / h
    pair = s.usable[:-1] & s.usable[1:]
    a, b = np.flatnonzero(pair), np.flatnonzero(pair) + 1
    # The weights put the damping's rate two thirds into interval k-1 and one third into k: a rate
    # linear between the intervals' middles is a sixth of the way from one mean rate to the other.
    ra, rb = w[a] + (w[b] - w[a]) / 6.0, w[b] - (w[b] - w[a]) / 6.0
    x = np.column_stack(
        [
            late[a] + early[b],
            0.5 * (h[a] + h[b]),
            -0.5 * (h[a] * ra + h[b] * rb),
            -0.5 * (h[a] * np.abs(ra) * ra + h[b] * np.abs(rb) * rb),
        ]
    )
    return w[b] - w[a], x, h[b]


def interval_fit(s: YawSeries) -> Array:
    """Equation-error least squares of the interval relation: theta = (M, N_r, N_rr, N_0).

    Consistent for exact headings (it is the held-moment form, not a central difference against one
    command); biased by compass noise and closed-loop disturbances, so only a starting point here.
    """
    dw, x, _h = interval_rows(s)
    c, *_ = np.linalg.lstsq(x, dw, rcond=None)
    if not c[0] > 0:
        return np.array([1.0, 0.0, 0.0, 0.0])
    return np.array([1.0 / c[0], c[2] / c[0], c[3] / c[0], c[1] / c[0]])


# --- prediction error: innovations form with a disturbance state ---------------------------


def head(s: YawSeries, intervals: int) -> YawSeries:
    """The first ``intervals`` intervals of a series (all of it when shorter)."""
    k = min(intervals, len(s.usable))
    return YawSeries(
        s.t_s[: k + 1], s.psi_rad[: k + 1], s.n_before_nm[:k], s.n_after_nm[:k], s.switch_s[:k], s.usable[:k]
    )


#: Readings after a start or a gap that only settle the predictor (not scored).
BURN_IN = 20
#: The fits use at most this many compass intervals (the first ones): their cost grows with the
#: log, and a few minutes of closed-loop data already pin the yaw row down.
PEM_MAX_INTERVALS = 6000


@dataclass(frozen=True)
class PredictionErrorFit:
    """theta = (M, N_r, N_rr, K_psi, K_r, K_d) with its covariance; the innovations' variance."""

    theta: Array
    cov: Array
    sse: float
    scored: int


def predict_innovations(s: YawSeries, th: Array, decay: float = 1.0, offset_nm: float = 0.0) -> Array:
    """One-step innovations (P, n+1) for P parameter sets ``th`` (P, 6); NaN where not scored.

    The predictor carries (heading, rate, disturbance moment): each reading corrects it by the
    gains times the innovation, then Eq. 8's yaw row carries it over the interval with the
    moment held (switching when the command was published), the disturbance ``offset_nm`` plus
    a Gauss-Markov part that shrinks by ``decay`` per interval (1: a random walk). A gap
    restarts it at the reading.
    """
    out: Array = K.innovations(
        s.t_s.astype(float), s.psi_rad.astype(float), s.usable, s.n_before_nm.astype(float),
        s.n_after_nm.astype(float), s.switch_s.astype(float), np.ascontiguousarray(th, dtype=float),
        float(decay), float(offset_nm), BURN_IN,
    )  # fmt: skip
    return out


def kalman_gains(m: float, h: float, q: float, r_var: float) -> Array:
    """Steady-state filter gains (heading, rate, disturbance) of the linearised yaw row.

    A random-walk disturbance of intensity ``q`` (N^2 m^2 / s) and compass noise variance ``r_var``
    (rad^2): the starting point of the fitted gains.
    """
    a = np.array([[1.0, h, h * h / (2 * m)], [0.0, 1.0, h / m], [0.0, 0.0, 1.0]])
    c, p = np.array([[1.0, 0.0, 0.0]]), np.eye(3) * 1e-2
    qm = np.diag([0.0, 0.0, q * h])
    k = np.zeros((3, 1))
    for _ in range(3000):
        k_new = p @ c.T / (float((c @ p @ c.T)[0, 0]) + r_var)
        p = a @ ((np.eye(3) - k_new @ c) @ p) @ a.T + qm
        # Stop once the gains have settled (a few hundred steps, not 3000: a quarter of a validation's time).
        if np.allclose(k_new, k, rtol=1e-10, atol=0.0):
            k = k_new
            break
        k = k_new
    return k.ravel()


def _innovations(s: YawSeries, th: Array, decay: float, offset_nm: float) -> tuple[Array, Array]:
    """Scored innovations and their Jacobian in theta by forward differences (one batched run)."""
    steps = 1e-6 * np.maximum(np.abs(th), np.array([0.05, 0.05, 0.05, 1e-3, 1e-2, 1e-2]))
    with np.errstate(all="ignore"):  # an unstable trial predictor is rejected by its non-finite cost
        big = predict_innovations(s, np.vstack([th, th + np.diag(steps)]), decay, offset_nm)
        ok = np.isfinite(big[0])
        jac = ((big[1:, ok] - big[0, ok]) / steps[:, None]).T
    return big[0, ok], jac


def fit_prediction_error(
    s: YawSeries, theta0: Array, *, decay: float = 1.0, offset_nm: float = 0.0, iterations: int = 15
) -> PredictionErrorFit:
    """Levenberg-Marquardt on the innovations from ``theta0`` = (M, N_r, N_rr, gains); see ``predict_innovations``."""
    s = head(s, PEM_MAX_INTERVALS)
    th = theta0.astype(float)
    e, jac = _innovations(s, th, decay, offset_nm)

    def propose(th: Array, fit: tuple[Array, Array], lam: float) -> Array:
        e, jac = fit
        hess = jac.T @ jac
        out: Array = th - np.linalg.solve(hess + lam * np.diag(np.diag(hess) + 1e-12), jac.T @ e)
        return out

    def evaluate(cand: Array) -> tuple[float, tuple[Array, Array]]:
        if not cand[0] > 0:
            return math.inf, (e, jac)
        e2, jac2 = _innovations(s, cand, decay, offset_nm)
        ok = len(e2) == len(e) and np.all(np.isfinite(jac2))
        return (float(e2 @ e2) if ok else math.inf), (e2, jac2)

    th, (e, jac), sse = levenberg_marquardt(propose, evaluate, th, (e, jac), float(e @ e), 1e-7, iterations)
    s2 = sse / max(len(e) - len(th), 1)
    return PredictionErrorFit(th, np.asarray(s2 * np.linalg.pinv(jac.T @ jac), dtype=float), sse, len(e))
