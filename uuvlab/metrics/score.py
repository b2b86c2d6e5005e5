"""Scoring one run: the paper's Table 6 and the other run metrics (DESIGN 7).

What each figure means (times ``t_s`` are seconds from the log's start):

* Table 6, over the evaluation window (``windows.Window``): ``max_abs_deviation_deg``
  (max |e_h|), ``mean_deviation_deg`` (mean e_h), ``std_deviation_deg``
  (population standard deviation, ddof = 0), one sample per compass reading.
* Also over the window: ``rms_deviation_deg``; ``iae_deg_s`` (integral of |e_h|
  dt, trapezoidal between consecutive readings, gaps not bridged);
  ``within_2deg_share`` / ``within_5deg_share`` (share of readings with
  |e_h| <= 2 / 5 deg; at a steady compass rate this is the share of time).
* Over the whole run: ``settling_time_s``, the ``t_s`` of the first reading
  from which |e_h| stays within ``settle_band_deg`` (5 deg) to the end of the
  run, None when the last reading is outside the band (never settles);
  ``overshoot_deg``, per stretch of constant target the largest excursion past
  the target on the side opposite to the first reading outside the 2 deg band
  (0 when it never crosses), the largest over the stretches.
* alpha3 (recorded plans with status OK / ONE_SIDE; re-run plans too with
  ``replay=True``): ``alpha3_initial_deg`` (the first), ``alpha3_settle_time_s``
  (``t_s`` of the first plan from which |alpha3| stays under 1 deg; None if it
  never does).
* Lateral offset, over the window's time span: from the sonar plans (status
  OK / ONE_SIDE only) and from ground truth when the log has it: mean, std,
  max |offset|, share within +-``lateral_band_m`` (0.1 m), final value.
* ``replay_verdict``: with ``replay=True``, the replay engine's verdict on the
  re-run against the recorded outputs (IDENTICAL, WITHIN_TOLERANCE, DIVERGED, ...).
* Over the whole run: ``saturation_share`` / ``yaw_saturation_share`` of the
  thruster commands; per probe ``sonar_valid_share_<probe>`` (a reading is
  valid when finite and within its own [min, max] range; None with no reading).

Only readings with a heading controller engaged are in the window (``engaged``: flight
modes, a silent node, no target); ``engaged_samples`` counts them and ``excluded_spans``
names the stretches left out. ``evaluated`` is False, with ``not_evaluated_reason``, when no
reading had a controller engaged or the window is empty or shorter than the stated minimum
(``windows.MIN_WINDOW_SAMPLES`` readings over ``windows.MIN_WINDOW_DURATION_S``); then the
window's figures and ``passed`` are None: NOT EVALUATED, never a pass. ``passed`` is the
verdict against ``Thresholds``; a run whose arrival window stays empty (the heading never
reached the target) fails. ``score_run`` gathers the figure groups (``figures``: one pure function
each) under the settings of ``settings``; the names and column types are
``catalog.FIGURES``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from .catalog import FIGURE_NAMES, FIGURES
from .deviation import DeviationSeries, Gap, find_gaps, heading_deviation
from .engaged import Engagement, engagement
from .errors import SettingsError
from .events import Event
from .figures import (
    GOOD_PLAN,
    alpha3_history,
    alpha3_summary,
    iae,
    in_span,
    lateral_stats,
    overshoot,
    saturation,
    settle_time,
    sonar_validity,
)
from .settings import ScoreSettings, Thresholds
from .windows import Window, effective_window, observed_s, too_short

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog
    from uuvlab.replay import ReplayResult

__all__ = [
    "FIGURES",
    "FIGURE_NAMES",
    "RunScore",
    "ScoreSettings",
    "Thresholds",
    "alpha3_history",
    "iae",
    "overshoot",
    "score_run",
    "settle_time",
    "sonar_validity",
]


@dataclass(frozen=True, eq=False)
class RunScore:
    """The score of one run.

    ``figures`` holds every name of ``FIGURES`` (None where a figure does not
    apply); ``failures`` why it failed (empty when passed); ``deviation`` the
    per-sample series; ``alpha3`` / ``rerun_alpha3`` frames ``t_s, alpha3_deg``.
    """

    path: str | None
    sha256: str | None
    figures: dict[str, Any]
    failures: tuple[str, ...]
    gaps: tuple[Gap, ...]
    deviation: pd.DataFrame
    alpha3: pd.DataFrame
    rerun_alpha3: pd.DataFrame | None
    settings: ScoreSettings
    #: the stretches left out of the window (``engaged.Engagement.excluded``: why, when, how many readings)
    excluded: tuple[Event, ...] = ()

    @property
    def passed(self) -> bool:
        """True when the run was evaluated and every configured threshold holds."""
        return bool(self.figures["passed"])

    @property
    def evaluated(self) -> bool:
        """False when the run could not be evaluated (``not_evaluated_reason`` says why): never a pass."""
        return bool(self.figures["evaluated"])

    def evaluation_notes(self) -> tuple[str, ...]:
        """What a reader needs beside Table 6, as sentences: why the run was not evaluated, which
        stretches were left out of the window and why, and a window other than the one asked for."""
        f = self.figures
        out = []
        if f.get("not_evaluated_reason"):
            out.append(f"Not evaluated: {f['not_evaluated_reason']}.")
        elif f.get("excluded_spans"):
            out.append(f"Left out (no heading controller engaged): {f['excluded_spans']}.")
        if f.get("window_note"):
            out.append(f"Window: {f['window_note']}.")
        return tuple(out)

    def __getattr__(self, name: str) -> Any:
        # Figures read as attributes (score.std_deviation_deg); only called for unknown names.
        figures = self.__dict__.get("figures")
        if figures is not None and name in figures:
            return figures[name]
        raise AttributeError(name)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``path``, ``sha256``, every flat figure, ``failures``, ``gaps``, ``excluded``,
        ``settings`` and ``series`` (per series: samples, first/last t_s, min/max)."""
        out: dict[str, Any] = {"path": self.path, "sha256": self.sha256}
        out.update({k: _plain(v) for k, v in self.figures.items()})
        out["failures"] = list(self.failures)
        out["gaps"] = [{"start_s": g.start_s, "duration_s": g.duration_s} for g in self.gaps]
        # the stretches left out of the window, each with why (its label) and how many readings
        out["excluded"] = [
            {"why": e.label, "start_s": e.start_s, "end_s": e.end_s, "readings": e.detail} for e in self.excluded
        ]
        out["settings"] = self.settings.to_dict()
        out["series"] = {
            "deviation": _series_summary(self.deviation, "deviation_deg"),
            "alpha3": _series_summary(self.alpha3, "alpha3_deg"),
            "rerun_alpha3": None if self.rerun_alpha3 is None else _series_summary(self.rerun_alpha3, "alpha3_deg"),
        }
        return out

    def to_pandas(self, what: str = "summary") -> pd.DataFrame:
        """``"summary"`` (default): one row, ``path``, ``sha256`` and every flat figure;
        ``"deviation"``: one row per compass reading (``t_s, stamp_ns, heading_deg,
        target_deg, deviation_deg, segment, in_window, engaged``); ``"alpha3"`` /
        ``"rerun_alpha3"``: ``t_s, alpha3_deg``."""
        if what == "summary":
            row = {"path": self.path, "sha256": self.sha256, **self.figures}
            return pd.DataFrame([row])
        if what == "deviation":
            return self.deviation.copy()
        if what == "alpha3":
            return self.alpha3.copy()
        if what == "rerun_alpha3":
            if self.rerun_alpha3 is None:
                raise SettingsError("to_pandas", "the run was scored without replay (replay=True)")
            return self.rerun_alpha3.copy()
        raise SettingsError("to_pandas", f"unknown table {what!r} (summary, deviation, alpha3, rerun_alpha3)")


def _plain(value: Any) -> Any:
    """numpy scalars -> Python scalars; NaN -> None (JSON has no NaN)."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _series_summary(frame: pd.DataFrame, column: str) -> dict[str, Any]:
    if frame.empty:
        return {"samples": 0, "first_t_s": None, "last_t_s": None, "min": None, "max": None}
    values = frame[column].to_numpy(dtype=float)
    t = frame["t_s"].to_numpy(dtype=float)
    return {
        "samples": int(len(frame)),
        "first_t_s": float(t[0]),
        "last_t_s": float(t[-1]),
        "min": float(values.min()),
        "max": float(values.max()),
    }


def _with_overrides(
    settings: ScoreSettings | None, window: Window | None, thresholds: Thresholds | None
) -> ScoreSettings:
    """``settings`` (default: the defaults) with ``window`` / ``thresholds`` put in when given."""
    s = settings or ScoreSettings()
    if window is None and thresholds is None:
        return s
    return replace(s, window=window or s.window, thresholds=thresholds or s.thresholds)


def _window_mask(window: Window, series: DeviationSeries, engaged: np.ndarray) -> np.ndarray:
    """The readings of the window that had a heading controller engaged (an arrival counts only among them)."""
    t = series.frame["t_s"].to_numpy(dtype=float)
    e = series.frame["deviation_deg"].to_numpy(dtype=float)
    mask, _, _ = window.mask(t, np.where(engaged, e, np.nan))
    inside: np.ndarray = mask & engaged
    return inside


#: The heading figures that judge the run (over the window; settling and overshoot over the run):
#: None when it is not evaluated (a settling time of a log flown in MANUAL judges nothing either).
JUDGED_FIGURES = (
    "settling_time_s",
    "overshoot_deg",
    "max_abs_deviation_deg",
    "mean_deviation_deg",
    "std_deviation_deg",
    "rms_deviation_deg",
    "iae_deg_s",
    "within_2deg_share",
    "within_5deg_share",
)


def _heading_figures(series: DeviationSeries, s: ScoreSettings, mask: np.ndarray) -> dict[str, Any]:
    """Table 6 and the other heading figures: over the window, and settling / overshoot over the run."""
    frame = series.frame
    t = frame["t_s"].to_numpy(dtype=float)
    e = frame["deviation_deg"].to_numpy(dtype=float)
    segments = frame["segment"].to_numpy()
    ew = e[mask]
    _, _, is_gap = find_gaps(t, s.gap_factor)
    pair, observed = observed_s(t, mask, is_gap if is_gap.size else np.zeros(max(t.size - 1, 0), dtype=bool))
    f: dict[str, Any] = {
        "window_samples": int(ew.size),
        "window_duration_s": observed,
        "heading_samples": int(e.size),
        "nan_samples": series.nan_samples,
        "untargeted_samples": series.untargeted_samples,
        "gap_count": len(series.gaps),
        "longest_gap_s": max((g.duration_s for g in series.gaps), default=None),
        "target_source": series.target_source,
        "target_changes": int(segments[-1]) if segments.size else 0,
        "settling_time_s": settle_time(t, e, s.settle_band_deg),
        "overshoot_deg": overshoot(e, segments, 2.0),
    }
    if ew.size:
        f.update(
            max_abs_deviation_deg=float(np.abs(ew).max()),
            mean_deviation_deg=float(ew.mean()),
            std_deviation_deg=float(ew.std(ddof=0)),
            rms_deviation_deg=float(np.sqrt(np.mean(ew**2))),
            # only intervals with both ends in the window: an excluded span or a gap is never bridged
            iae_deg_s=iae(t, e, ~pair),
            within_2deg_share=float((np.abs(ew) <= 2.0).mean()),
            within_5deg_share=float((np.abs(ew) <= 5.0).mean()),
        )
    return f


def _not_evaluated(
    eng: Engagement, window: Window, series: DeviationSeries, f: dict[str, Any], s: ScoreSettings
) -> str | None:
    """Why the run cannot be evaluated (no engaged reading, an empty or too short window), or None.

    An arrival window that stays empty is not here: the heading never reached the target, a FAIL
    (``Thresholds.failures`` says so)."""
    if not eng.any_engaged:
        return f"no heading controller engaged anywhere in the log: {eng.describe()}"
    samples = int(f["window_samples"])
    if samples == 0:
        if window.kind == "arrival":
            return None
        t = series.frame["t_s"].to_numpy(dtype=float)[eng.engaged]
        return (
            f"the window ({window.describe()}) holds no reading with a heading controller engaged "
            f"(those are at t = {t.min():.1f} .. {t.max():.1f} s): --window whole scores them all"
        )
    return too_short(samples, float(f["window_duration_s"]), s.min_window_samples, s.min_window_duration_s)


def _rerun_plans(
    log: MissionLog, s: ScoreSettings, rerun_plan: pd.DataFrame | None
) -> tuple[pd.DataFrame | None, str | None]:
    """The re-run plans to score (given, or from a replay when the settings ask) and the replay verdict."""
    if rerun_plan is not None or not s.replay:
        return rerun_plan, None
    from uuvlab.replay import replay  # imported only when asked: replay is the heavy part

    result: ReplayResult = replay(log, overrides=dict(s.replay_overrides) or None)
    return result.plan, result.verdict


def _alpha3_figures(hist: pd.DataFrame, rerun_hist: pd.DataFrame | None) -> dict[str, Any]:
    """alpha3 of the recorded plans, and of the re-run plans when there are any."""
    f: dict[str, Any] = {"alpha3_samples": int(len(hist))}
    f["alpha3_initial_deg"], f["alpha3_settle_time_s"] = alpha3_summary(hist)
    if rerun_hist is not None:
        f["rerun_alpha3_initial_deg"], f["rerun_alpha3_settle_time_s"] = alpha3_summary(rerun_hist)
    return f


def _lateral_figures(log: MissionLog, start: float | None, end: float | None, band_m: float) -> dict[str, Any]:
    """Lateral offset over the window's time span: from the good plans and from ground truth."""
    plans = in_span(log.plan, start, end)
    if not plans.empty:
        plans = plans.sort_values(["stamp_ns", "seq"], kind="stable")
        plans = plans[plans["status"].isin(GOOD_PLAN)]
    lat = plans["lateral_offset_m"].to_numpy(dtype=float) if not plans.empty else np.zeros(0)
    gt = in_span(log.ground_truth, start, end)
    if not gt.empty:
        gt = gt.sort_values(["stamp_ns", "seq"], kind="stable")
    glat = gt["lateral_offset_m"].to_numpy(dtype=float) if not gt.empty else np.zeros(0)
    return {
        **lateral_stats(lat[np.isfinite(lat)], band_m, "lateral"),
        **lateral_stats(glat[np.isfinite(glat)], band_m, "gt_lateral"),
    }


def score_run(
    log: MissionLog,
    window: Window | None = None,
    thresholds: Thresholds | None = None,
    *,
    settings: ScoreSettings | None = None,
    rerun_plan: pd.DataFrame | None = None,
) -> RunScore:
    """Score one MissionLog (see the module docstring for every figure).

    ``settings`` carries everything at once (window, thresholds, bands,
    replay); ``window`` / ``thresholds`` override its fields. With
    ``settings.replay`` the log is re-run through ``uuvlab.replay`` and the
    re-run alpha3 history scored too; ``rerun_plan`` supplies re-run plans
    already computed (a ``ReplayResult.plan``) instead.
    Raises ``MetricsError`` when the run has no compass heading or no target.
    """
    s = _with_overrides(settings, window, thresholds)
    series = heading_deviation(log, s.gap_factor)
    eng = engagement(log, series, gap_factor=s.gap_factor)
    rule, note = effective_window(s.window, series.frame["target_deg"].to_numpy(dtype=float))
    mask = _window_mask(rule, series, eng.engaged)
    f: dict[str, Any] = dict.fromkeys(FIGURE_NAMES)  # every figure, in report order; None where it does not apply
    f.update(_heading_figures(series, s, mask))
    reason = _not_evaluated(eng, rule, series, f, s)
    if reason is not None:  # no Table 6 beside NOT EVALUATED: a std of one reading would read as a result
        f.update(dict.fromkeys(JUDGED_FIGURES))
    sel = series.frame["t_s"].to_numpy(dtype=float)[mask]
    w_start, w_end = (float(sel[0]), float(sel[-1])) if sel.size else (None, None)
    f.update(
        window_start_s=w_start,
        window_end_s=w_end,
        engaged_samples=int(eng.engaged.sum()),
        excluded_spans=eng.describe() or None,
        window_note=note,
    )
    hist = alpha3_history(log.plan)
    rerun_plan, f["replay_verdict"] = _rerun_plans(log, s, rerun_plan)
    rerun_hist = None if rerun_plan is None else alpha3_history(rerun_plan)
    f.update(_alpha3_figures(hist, rerun_hist))
    f.update(_lateral_figures(log, w_start, w_end, s.lateral_band_m))
    f.update(saturation(log.thrusters))
    f.update(sonar_validity(log.ranges))
    f["duration_s"] = float(log.meta.duration_s)
    failures = tuple(s.thresholds.failures(f)) if reason is None else ()
    f.update(evaluated=reason is None, not_evaluated_reason=reason, passed=None if reason else not failures)
    return RunScore(
        path=str(log.meta.path),
        sha256=log.meta.sha256,
        figures={k: _plain(v) for k, v in f.items()},
        failures=failures,
        gaps=series.gaps,
        deviation=series.frame.assign(in_window=mask, engaged=eng.engaged),
        alpha3=hist,
        rerun_alpha3=rerun_hist,
        settings=s,
        excluded=eng.excluded,
    )
