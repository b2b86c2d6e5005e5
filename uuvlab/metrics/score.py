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

``passed`` is the verdict against ``Thresholds``; a run with an empty window
fails.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np
import pandas as pd

from uuvlab.onboard import PROBES, PlanStatus

from .deviation import DeviationSeries, Gap, find_gaps, heading_deviation
from .errors import SettingsError
from .windows import Window

_GOOD_PLAN = (PlanStatus.OK, PlanStatus.ONE_SIDE)


@dataclass(frozen=True)
class Thresholds:
    """Pass/fail limits; None switches a check off. Default: the paper's std <= 3 deg."""

    max_std_deviation_deg: float | None = 3.0
    max_abs_deviation_deg: float | None = None
    max_abs_mean_deviation_deg: float | None = None
    max_settling_time_s: float | None = None
    min_within_5deg_share: float | None = None
    max_lateral_abs_m: float | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise SettingsError(f"thresholds.{f.name}", f"must be a number >= 0 or absent, got {value!r}")
            object.__setattr__(self, f.name, float(value))

    @classmethod
    def from_dict(cls, data: Any) -> Thresholds:
        """Build from a campaign.toml ``[thresholds]`` table; unknown keys are errors."""
        if not isinstance(data, Mapping):
            raise SettingsError("thresholds", f"expected a table, got {type(data).__name__}")
        known = {f.name for f in fields(cls)}
        for key in data:
            if key not in known:
                raise SettingsError(f"thresholds.{key}", f"unknown key (known: {', '.join(sorted(known))})")
        return cls(**dict(data))

    def to_dict(self) -> dict[str, float | None]:
        """JSON-ready form (part of the scoring config hash)."""
        return asdict(self)

    def failures(self, figures: Mapping[str, Any]) -> list[str]:
        """The checks the figures fail, as readable sentences (empty: passed)."""
        out: list[str] = []
        if figures.get("window_samples", 0) == 0:
            return ["evaluation window is empty (the heading never reached the band)"]

        def over(limit: float | None, value: float | None, text: str) -> None:
            if limit is None:
                return
            if value is None or not math.isfinite(value) or value > limit:
                out.append(f"{text} {_fmt(value)} > {limit:g}")

        over(self.max_std_deviation_deg, figures.get("std_deviation_deg"), "std deviation (deg)")
        over(self.max_abs_deviation_deg, figures.get("max_abs_deviation_deg"), "max |deviation| (deg)")
        mean = figures.get("mean_deviation_deg")
        over(self.max_abs_mean_deviation_deg, None if mean is None else abs(mean), "|mean deviation| (deg)")
        over(self.max_settling_time_s, figures.get("settling_time_s"), "settling time (s)")
        over(self.max_lateral_abs_m, figures.get("lateral_max_abs_m"), "max |lateral offset| (m)")
        share = figures.get("within_5deg_share")
        if self.min_within_5deg_share is not None and (share is None or share < self.min_within_5deg_share):
            out.append(f"share within 5 deg {_fmt(share)} < {self.min_within_5deg_share:g}")
        return out


def _fmt(value: float | None) -> str:
    return "none" if value is None else f"{value:.3f}"


@dataclass(frozen=True)
class ScoreSettings:
    """Everything besides the log that decides a score; its hash keys the campaign store."""

    window: Window = field(default_factory=Window)
    thresholds: Thresholds = field(default_factory=Thresholds)
    settle_band_deg: float = 5.0
    lateral_band_m: float = 0.1
    gap_factor: float = 3.0
    replay: bool = False
    replay_overrides: tuple[tuple[str, Any], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, canonical form."""
        return {
            "window": self.window.to_dict(),
            "thresholds": self.thresholds.to_dict(),
            "settle_band_deg": self.settle_band_deg,
            "lateral_band_m": self.lateral_band_m,
            "gap_factor": self.gap_factor,
            "replay": self.replay,
            "replay_overrides": [list(kv) for kv in self.replay_overrides],
        }

    def config_hash(self) -> str:
        """sha256 (hex, first 16 digits) of the canonical JSON of the settings."""
        import hashlib

        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]


#: Flat scalar figures of a RunScore, with their DuckDB column types, in report order.
FIGURES: tuple[tuple[str, str], ...] = (
    ("max_abs_deviation_deg", "DOUBLE"),
    ("mean_deviation_deg", "DOUBLE"),
    ("std_deviation_deg", "DOUBLE"),
    ("settling_time_s", "DOUBLE"),
    ("overshoot_deg", "DOUBLE"),
    ("rms_deviation_deg", "DOUBLE"),
    ("iae_deg_s", "DOUBLE"),
    ("within_2deg_share", "DOUBLE"),
    ("within_5deg_share", "DOUBLE"),
    ("window_start_s", "DOUBLE"),
    ("window_end_s", "DOUBLE"),
    ("window_samples", "BIGINT"),
    ("heading_samples", "BIGINT"),
    ("nan_samples", "BIGINT"),
    ("untargeted_samples", "BIGINT"),
    ("gap_count", "BIGINT"),
    ("longest_gap_s", "DOUBLE"),
    ("target_source", "VARCHAR"),
    ("target_changes", "BIGINT"),
    ("alpha3_initial_deg", "DOUBLE"),
    ("alpha3_settle_time_s", "DOUBLE"),
    ("alpha3_samples", "BIGINT"),
    ("rerun_alpha3_initial_deg", "DOUBLE"),
    ("rerun_alpha3_settle_time_s", "DOUBLE"),
    ("replay_verdict", "VARCHAR"),
    ("lateral_mean_m", "DOUBLE"),
    ("lateral_std_m", "DOUBLE"),
    ("lateral_max_abs_m", "DOUBLE"),
    ("lateral_within_band_share", "DOUBLE"),
    ("lateral_final_m", "DOUBLE"),
    ("lateral_samples", "BIGINT"),
    ("gt_lateral_mean_m", "DOUBLE"),
    ("gt_lateral_std_m", "DOUBLE"),
    ("gt_lateral_max_abs_m", "DOUBLE"),
    ("gt_lateral_within_band_share", "DOUBLE"),
    ("gt_lateral_final_m", "DOUBLE"),
    ("gt_lateral_samples", "BIGINT"),
    ("saturation_share", "DOUBLE"),
    ("yaw_saturation_share", "DOUBLE"),
    ("thruster_samples", "BIGINT"),
    *((f"sonar_valid_share_{p}", "DOUBLE") for p in PROBES),
    ("duration_s", "DOUBLE"),
    ("passed", "BOOLEAN"),
)
FIGURE_NAMES: tuple[str, ...] = tuple(name for name, _ in FIGURES)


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

    @property
    def passed(self) -> bool:
        """True when every configured threshold holds."""
        return bool(self.figures["passed"])

    def __getattr__(self, name: str) -> Any:
        # Figures read as attributes (score.std_deviation_deg); only called for unknown names.
        figures = self.__dict__.get("figures")
        if figures is not None and name in figures:
            return figures[name]
        raise AttributeError(name)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``path``, ``sha256``, every flat figure, ``failures``, ``gaps``,
        ``settings`` and ``series`` (per series: samples, first/last t_s, min/max)."""
        out: dict[str, Any] = {"path": self.path, "sha256": self.sha256}
        out.update({k: _plain(v) for k, v in self.figures.items()})
        out["failures"] = list(self.failures)
        out["gaps"] = [{"start_s": g.start_s, "duration_s": g.duration_s} for g in self.gaps]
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
        target_deg, deviation_deg, segment, in_window``); ``"alpha3"`` /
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


def settle_time(t_s: np.ndarray, values: np.ndarray, band: float, strict: bool = False) -> float | None:
    """``t_s`` of the first sample from which |value| stays within ``band`` to the end.

    ``strict`` uses ``< band`` instead of ``<= band``. None when the last sample
    is outside (or there is no sample).
    """
    if values.size == 0:
        return None
    inside = np.abs(values) < band if strict else np.abs(values) <= band
    if not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    first = 0 if outside.size == 0 else int(outside[-1]) + 1
    return float(t_s[first])


def overshoot(deviation: np.ndarray, segments: np.ndarray, band_deg: float) -> float:
    """Largest excursion past the target, opposite to the initial error (see module doc)."""
    worst = 0.0
    for seg in np.unique(segments):
        e = deviation[segments == seg]
        out = np.flatnonzero(np.abs(e) > band_deg)
        if out.size == 0:
            continue
        sign = math.copysign(1.0, e[out[0]])
        worst = max(worst, float(np.max(-sign * e[out[0] :])))
    return worst


def iae(t_s: np.ndarray, deviation: np.ndarray, is_gap: np.ndarray) -> float:
    """Integral of |e| dt (deg s), trapezoidal, skipping gap intervals."""
    if t_s.size < 2:
        return 0.0
    a = np.abs(deviation)
    pieces = 0.5 * (a[1:] + a[:-1]) * np.diff(t_s)
    return float(pieces[~is_gap].sum())


def _lateral_stats(values: np.ndarray, band_m: float, prefix: str) -> dict[str, Any]:
    n = int(values.size)
    if n == 0:
        return {
            f"{prefix}_mean_m": None,
            f"{prefix}_std_m": None,
            f"{prefix}_max_abs_m": None,
            f"{prefix}_within_band_share": None,
            f"{prefix}_final_m": None,
            f"{prefix}_samples": 0,
        }
    return {
        f"{prefix}_mean_m": float(values.mean()),
        f"{prefix}_std_m": float(values.std(ddof=0)),
        f"{prefix}_max_abs_m": float(np.abs(values).max()),
        f"{prefix}_within_band_share": float((np.abs(values) <= band_m).mean()),
        f"{prefix}_final_m": float(values[-1]),
        f"{prefix}_samples": n,
    }


def _in_span(frame: pd.DataFrame, start: float | None, end: float | None) -> pd.DataFrame:
    if start is None or frame.empty:
        return frame.iloc[0:0]
    t = frame["t_s"].to_numpy(dtype=float)
    return frame[(t >= start) & (t <= end)]


def alpha3_history(plans: pd.DataFrame) -> pd.DataFrame:
    """``t_s, alpha3_deg`` of the plans with status OK / ONE_SIDE and a finite alpha3, in stamp order."""
    if plans.empty:
        return pd.DataFrame({"t_s": np.zeros(0), "alpha3_deg": np.zeros(0)})
    p = plans.sort_values(["stamp_ns", "seq"], kind="stable") if "seq" in plans else plans.sort_values("stamp_ns")
    p = p[p["status"].isin(_GOOD_PLAN) & np.isfinite(p["alpha3_deg"].to_numpy(dtype=float))]
    return pd.DataFrame({"t_s": p["t_s"].to_numpy(dtype=float), "alpha3_deg": p["alpha3_deg"].to_numpy(dtype=float)})


def _alpha3_summary(hist: pd.DataFrame) -> tuple[float | None, float | None]:
    if hist.empty:
        return None, None
    a = hist["alpha3_deg"].to_numpy(dtype=float)
    return float(a[0]), settle_time(hist["t_s"].to_numpy(dtype=float), a, 1.0, strict=True)


def sonar_validity(ranges: pd.DataFrame) -> dict[str, float | None]:
    """Per probe, the share of readings that are finite and within their own [min, max]."""
    out: dict[str, float | None] = {}
    for probe in PROBES:
        rows = ranges[ranges["probe"] == probe] if not ranges.empty else ranges
        if rows.empty:
            out[f"sonar_valid_share_{probe}"] = None
            continue
        r = rows["range_m"].to_numpy(dtype=float)
        lo = rows["min_range_m"].to_numpy(dtype=float)
        hi = rows["max_range_m"].to_numpy(dtype=float)
        with np.errstate(invalid="ignore"):
            valid = np.isfinite(r) & (r >= lo) & (r <= hi)
        out[f"sonar_valid_share_{probe}"] = float(valid.mean())
    return out


def _rerun(log: Any, settings: ScoreSettings) -> Any:
    from uuvlab.replay import replay  # imported only when asked: replay is the heavy part

    overrides = dict(settings.replay_overrides) or None
    return replay(log, overrides=overrides)


def score_run(
    log: Any,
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
    s = settings or ScoreSettings()
    if window is not None or thresholds is not None:
        s = ScoreSettings(
            window or s.window,
            thresholds or s.thresholds,
            s.settle_band_deg,
            s.lateral_band_m,
            s.gap_factor,
            s.replay,
            s.replay_overrides,
        )
    series: DeviationSeries = heading_deviation(log, s.gap_factor)
    frame = series.frame
    t = frame["t_s"].to_numpy(dtype=float)
    e = frame["deviation_deg"].to_numpy(dtype=float)
    segments = frame["segment"].to_numpy()
    _, _, is_gap = find_gaps(t, s.gap_factor)
    mask, w_start, w_end = s.window.mask(t, e)
    ew = e[mask]
    f: dict[str, Any] = dict.fromkeys(FIGURE_NAMES)
    f.update(
        window_start_s=w_start,
        window_end_s=w_end,
        window_samples=int(ew.size),
        heading_samples=int(e.size),
        nan_samples=series.nan_samples,
        untargeted_samples=series.untargeted_samples,
        gap_count=len(series.gaps),
        longest_gap_s=max((g.duration_s for g in series.gaps), default=None),
        target_source=series.target_source,
        target_changes=int(segments[-1]) if segments.size else 0,
    )
    if ew.size:
        idx = np.flatnonzero(mask)
        # Gap flags of the intervals between consecutive window samples (the window is contiguous).
        w_gap = is_gap[idx[0] : idx[-1]] if is_gap.size else np.zeros(0, dtype=bool)
        f.update(
            max_abs_deviation_deg=float(np.abs(ew).max()),
            mean_deviation_deg=float(ew.mean()),
            std_deviation_deg=float(ew.std(ddof=0)),
            rms_deviation_deg=float(np.sqrt(np.mean(ew**2))),
            iae_deg_s=iae(t[mask], ew, w_gap),
            within_2deg_share=float((np.abs(ew) <= 2.0).mean()),
            within_5deg_share=float((np.abs(ew) <= 5.0).mean()),
        )
    f["settling_time_s"] = settle_time(t, e, s.settle_band_deg)
    f["overshoot_deg"] = overshoot(e, segments, 2.0)

    hist = alpha3_history(log.plan)
    f["alpha3_initial_deg"], f["alpha3_settle_time_s"] = _alpha3_summary(hist)
    f["alpha3_samples"] = int(len(hist))
    rerun_hist: pd.DataFrame | None = None
    if rerun_plan is None and s.replay:
        rerun = _rerun(log, s)
        rerun_plan = rerun.plan
        f["replay_verdict"] = rerun.verdict
    if rerun_plan is not None:
        rerun_hist = alpha3_history(rerun_plan)
        f["rerun_alpha3_initial_deg"], f["rerun_alpha3_settle_time_s"] = _alpha3_summary(rerun_hist)

    plans = _in_span(log.plan, w_start, w_end)
    if not plans.empty:
        plans = plans.sort_values(["stamp_ns", "seq"], kind="stable")
        plans = plans[plans["status"].isin(_GOOD_PLAN)]
    lat = plans["lateral_offset_m"].to_numpy(dtype=float) if not plans.empty else np.zeros(0)
    f.update(_lateral_stats(lat[np.isfinite(lat)], s.lateral_band_m, "lateral"))
    gt = _in_span(log.ground_truth, w_start, w_end)
    if not gt.empty:
        gt = gt.sort_values(["stamp_ns", "seq"], kind="stable")
    glat = gt["lateral_offset_m"].to_numpy(dtype=float) if not gt.empty else np.zeros(0)
    f.update(_lateral_stats(glat[np.isfinite(glat)], s.lateral_band_m, "gt_lateral"))

    thr = log.thrusters
    f["thruster_samples"] = int(len(thr))
    if len(thr):
        f["saturation_share"] = float(thr["saturated"].astype(bool).mean())
        f["yaw_saturation_share"] = float(thr["yaw_saturated"].astype(bool).mean())
    f.update(sonar_validity(log.ranges))
    meta = getattr(log, "meta", None)
    duration = getattr(meta, "duration_s", None)
    f["duration_s"] = None if duration is None else float(duration)

    failures = tuple(s.thresholds.failures(f))
    f["passed"] = not failures
    dev = frame.copy()
    dev["in_window"] = mask
    path = getattr(meta, "path", None)
    return RunScore(
        path=None if path is None else str(path),
        sha256=getattr(meta, "sha256", None),
        figures={k: _plain(v) for k, v in f.items()},
        failures=failures,
        gaps=series.gaps,
        deviation=dev,
        alpha3=hist,
        rerun_alpha3=rerun_hist,
        settings=s,
    )
