"""Heading deviation from the target active at each instant (DESIGN 7).

``e_h(t) = wrap180(phi(t) - phi_T(t))``, one sample per compass reading.
``phi_T(t)`` is the latest /heading/target at or before the reading's stamp.
Before the first target (or when the log has none) the target is, in order:
the recorded controller config's ``initial_target_heading_deg``; else the
``target_heading_deg`` of the recorded plans (the latest plan at or before the
reading, the first plan before that); else the run cannot be scored
(``MetricsError``). Compass readings before the first target that none of
these covers are dropped and counted as ``untargeted_samples``.

NaN headings are dropped and counted (``nan_samples``). A gap is an interval
between consecutive kept readings longer than ``gap_factor`` times the median
interval; gaps are reported, and the integral figures do not bridge them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from uuvlab.logs.angles import wrap180_array
from uuvlab.logs.explain import why_empty

from .errors import MetricsError

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog

#: Columns of ``DeviationSeries.frame``.
SERIES_COLUMNS = ("t_s", "stamp_ns", "heading_deg", "target_deg", "deviation_deg", "segment")


@dataclass(frozen=True)
class Gap:
    """A stretch with no usable compass reading: from ``start_s`` for ``duration_s``."""

    start_s: float
    duration_s: float


@dataclass(frozen=True, eq=False)
class DeviationSeries:
    """The per-sample heading deviation of one run.

    ``frame`` has the columns of ``SERIES_COLUMNS``: ``segment`` numbers the
    stretches of constant target (0, 1, ... at every target change).
    ``target_source`` says where the target came from: ``"topic"``,
    ``"given"`` (a target the user gave, ``MissionLog.with_target``), ``"config"`` (initial target of the recorded config) or ``"plans"``.
    """

    frame: pd.DataFrame
    nan_samples: int
    untargeted_samples: int
    target_source: str
    gaps: tuple[Gap, ...] = field(default_factory=tuple)
    nominal_interval_s: float | None = None
    #: first and last ``t_s`` of the readings dropped for want of a target (None: none dropped)
    untargeted_span_s: tuple[float, float] | None = None


def _sorted(frame: pd.DataFrame) -> pd.DataFrame:
    """Rows in stamp order, ties in file order (``seq``)."""
    if frame.empty:
        return frame
    return frame.sort_values(["stamp_ns", "seq"], kind="stable")


def _initial_target_from_config(log: MissionLog) -> float | None:
    """The recorded config's initial target, or None (no config, an unusable one, or no initial target)."""
    cfg = log.controller_config()
    value = None if cfg is None else cfg.initial_target_heading_deg
    return None if value is None or not np.isfinite(value) else float(value)


def target_steps(log: MissionLog) -> tuple[np.ndarray, np.ndarray, float | None, str]:
    """The target heading as a step function of the stamp.

    Returns ``(stamps_ns, targets_deg, before_first_deg, source)``: the target
    is ``targets_deg[i]`` from ``stamps_ns[i]`` on, and ``before_first_deg``
    (None: unknown) before the first stamp.
    """
    tgt = _sorted(log.target)
    tgt = tgt[np.isfinite(tgt["heading_deg"].to_numpy(dtype=float))] if not tgt.empty else tgt
    plans = _sorted(log.plan)
    if not plans.empty:
        plans = plans[np.isfinite(plans["target_heading_deg"].to_numpy(dtype=float))]
    from_config = _initial_target_from_config(log)
    first_plan = float(plans["target_heading_deg"].iloc[0]) if not plans.empty else None
    if not tgt.empty:
        before = from_config if from_config is not None else first_plan
        # a target the user gave for a log without one (MissionLog.with_target) is named as such
        given = str(getattr(log, "target_origin", "log")).startswith("given")
        source = "given" if given else "topic"
        return (tgt["stamp_ns"].to_numpy(dtype=np.int64), tgt["heading_deg"].to_numpy(dtype=float), before, source)
    if from_config is not None:
        return np.zeros(0, dtype=np.int64), np.zeros(0), from_config, "config"
    if first_plan is not None:
        return (
            plans["stamp_ns"].to_numpy(dtype=np.int64),
            plans["target_heading_deg"].to_numpy(dtype=float),
            first_plan,
            "plans",
        )
    topics = ", ".join(dict.fromkeys(s.topic for s in log.signal_map.for_signal("target")))
    where = f"no {topics} message" if topics else "no topic mapped as [target]"
    raise MetricsError(
        log.meta.path,
        f"no target heading: {where}, no initial_target_heading_deg in the recorded config and no recorded plan "
        "(give one: --target-deg, or target_deg in campaign.toml)",
    )


def find_gaps(t_s: np.ndarray, gap_factor: float = 3.0) -> tuple[tuple[Gap, ...], float | None, np.ndarray]:
    """Gaps in a sorted time series; also its median interval and a per-interval gap mask."""
    if t_s.size < 2:
        return (), None, np.zeros(0, dtype=bool)
    dt = np.diff(t_s)
    positive = dt[dt > 0]
    nominal = float(np.median(positive)) if positive.size else None
    if nominal is None:
        return (), None, np.zeros(dt.shape, dtype=bool)
    is_gap = dt > gap_factor * nominal
    gaps = tuple(Gap(float(t_s[i]), float(dt[i])) for i in np.flatnonzero(is_gap))
    return gaps, nominal, is_gap


def heading_deviation(log: MissionLog, gap_factor: float = 3.0) -> DeviationSeries:
    """The heading deviation series of a MissionLog (see the module docstring)."""
    heading = _sorted(log.heading)
    if heading.empty:
        raise MetricsError(log.meta.path, why_empty(log, "heading"))
    stamps, targets, before, source = target_steps(log)
    phi = heading["heading_deg"].to_numpy(dtype=float)
    finite = np.isfinite(phi)
    nan_samples = int((~finite).sum())
    heading = heading[finite]
    phi = phi[finite]
    stamp_ns = heading["stamp_ns"].to_numpy(dtype=np.int64)
    idx = np.searchsorted(stamps, stamp_ns, side="right") - 1
    target = np.where(
        idx >= 0, targets[np.clip(idx, 0, None)] if targets.size else np.nan, np.nan if before is None else before
    )
    covered = np.isfinite(target)
    untargeted = int((~covered).sum())
    if not covered.any():
        raise MetricsError(
            log.meta.path,
            "no compass reading has a target heading (all precede the first /heading/target and there is no fallback)",
        )
    all_t = heading["t_s"].to_numpy(dtype=float)
    dropped = all_t[~covered]
    untargeted_span = (float(dropped.min()), float(dropped.max())) if dropped.size else None
    t_s = all_t[covered]
    target = target[covered]
    # A segment is a stretch of constant target; a repeated identical target is not a change.
    change = np.concatenate([[False], np.diff(target) != 0])
    frame = pd.DataFrame(
        {
            "t_s": t_s,
            "stamp_ns": stamp_ns[covered],
            "heading_deg": phi[covered],
            "target_deg": target,
            "deviation_deg": wrap180_array(phi[covered] - target),
            "segment": np.cumsum(change).astype(np.int64),
        }
    )
    gaps, nominal, _ = find_gaps(t_s, gap_factor)
    return DeviationSeries(frame, nan_samples, untargeted, source, gaps, nominal, untargeted_span)
