"""Heading deviation from the target active at each instant, on hand-built logs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uuvlab.logs.angles import wrap180_array
from uuvlab.logs.model import MissionLog
from uuvlab.metrics import MetricsError, heading_deviation
from uuvlab.metrics.deviation import find_gaps, target_steps
from uuvlab.onboard import ControllerConfig

from .helpers import headings, make_log, table, targets


def _dev(log: MissionLog) -> list[float]:
    return list(heading_deviation(log).frame["deviation_deg"])


def test_wrap_across_north() -> None:
    log = make_log(heading=headings([1.0, 2.0, 3.0], [359.0, 1.0, 180.0]), target=targets([(0.0, 0.0)]))
    # 359 - 0 = -1 (not 359); 1 - 0 = 1; 180 - 0 stays 180 (wrap180 is (-180, 180]).
    assert _dev(log) == pytest.approx([-1.0, 1.0, 180.0])
    w = wrap180_array([190.0, -190.0, 540.0, math.nan])
    assert w[:3].tolist() == [-170.0, 170.0, 180.0] and math.isnan(w[3])


def test_target_change_mid_run_uses_the_target_active_at_each_instant() -> None:
    # Target 10 from t=0, 350 from t=2 (a bend), 350 again at t=3 (a repeat, not a change).
    log = make_log(
        heading=headings([1.0, 1.5, 2.0, 3.0, 4.0], [12.0, 9.0, 355.0, 348.0, 2.0]),
        target=targets([(0.0, 10.0), (2.0, 350.0), (3.0, 350.0)]),
    )
    s = heading_deviation(log)
    # 12-10 = 2, 9-10 = -1, 355-350 = 5 (a reading at exactly t=2 uses the new target), 348-350 = -2,
    # 2-350 = wrap(-348) = 12
    assert s.frame["deviation_deg"].tolist() == pytest.approx([2.0, -1.0, 5.0, -2.0, 12.0])
    assert s.frame["target_deg"].tolist() == [10.0, 10.0, 350.0, 350.0, 350.0]
    assert s.frame["segment"].tolist() == [0, 0, 1, 1, 1]
    assert s.target_source == "topic"


def test_target_given_by_stamp_not_file_order() -> None:
    # The target message is stored late (log time) but stamped before the reading.
    tgt = table("target", [{"t_s": 0.5, "heading_deg": 90.0, "log_time_ns": 9_000_000_000}])
    log = make_log(heading=headings([1.0], [91.0]), target=tgt)
    assert _dev(log) == pytest.approx([1.0])


def test_fallbacks_before_the_first_target() -> None:
    h = headings([1.0, 2.0, 3.0], [5.0, 6.0, 7.0])
    # The recorded config's initial target covers the readings before the first target message.
    cfg = ControllerConfig(initial_target_heading_deg=4.0)
    s = heading_deviation(make_log(heading=h, target=targets([(2.5, 8.0)]), config=cfg))
    assert s.frame["deviation_deg"].tolist() == pytest.approx([1.0, 2.0, -1.0]) and s.target_source == "topic"
    # Config only, no target topic: the initial target throughout.
    c = heading_deviation(make_log(heading=h, config=cfg))
    assert c.frame["deviation_deg"].tolist() == pytest.approx([1.0, 2.0, 3.0]) and c.target_source == "config"
    # No target topic, no config: the recorded plans' target, latest at or before each reading
    # (the first plan's before the first plan).
    plans = table(
        "plan",
        [
            {"t_s": 1.5, "target_heading_deg": 3.0, "alpha3_deg": 0.0, "status": "OK"},
            {"t_s": 2.5, "target_heading_deg": 10.0, "alpha3_deg": 0.0, "status": "OK"},
        ],
    )
    p = heading_deviation(make_log(heading=h, plan=plans))
    assert p.target_source == "plans"
    assert p.frame["deviation_deg"].tolist() == pytest.approx([2.0, 3.0, -3.0])
    # A target topic and no fallback: the reading before the first target is dropped and counted.
    d = heading_deviation(make_log(heading=h, target=targets([(1.5, 6.0)])))
    assert d.untargeted_samples == 1 and d.frame["t_s"].tolist() == [2.0, 3.0]


def test_target_steps() -> None:
    log = make_log(target=targets([(2.0, 20.0), (1.0, 10.0), (3.0, math.nan)]))
    stamps, values, before, source = target_steps(log)
    # In stamp order; a NaN target is no target.
    assert stamps.tolist() == [1_000_000_000, 2_000_000_000] and values.tolist() == [10.0, 20.0]
    assert (before, source) == (None, "topic")


def test_nan_readings_are_dropped_and_counted() -> None:
    log = make_log(heading=headings([1.0, 2.0, 3.0, 4.0], [1.0, math.nan, 2.0, math.nan]), target=targets([(0, 0)]))
    s = heading_deviation(log)
    assert s.nan_samples == 2 and s.frame["t_s"].tolist() == [1.0, 3.0]


def test_gaps() -> None:
    # Intervals 0.1 x 4, then 0.35 (3.5x the 0.1 median: a gap), then 0.3 (3x: not more, no gap).
    t = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.75, 1.05])
    gaps, nominal, is_gap = find_gaps(t, 3.0)
    assert nominal == pytest.approx(0.1)
    assert is_gap.tolist() == [False, False, False, False, True, False]
    assert len(gaps) == 1 and gaps[0].start_s == 0.4 and gaps[0].duration_s == pytest.approx(0.35)
    gaps1, nominal1, is_gap1 = find_gaps(np.array([1.0]), 3.0)
    assert (gaps1, nominal1, is_gap1.size) == ((), None, 0)
    # Only repeated stamps: no positive interval, no nominal rate, no gap.
    same = find_gaps(np.array([1.0, 1.0, 1.0]), 3.0)
    assert (same[0], same[1], same[2].tolist()) == ((), None, [False, False])
    # The series of a log reports the same gaps and median interval.
    s = heading_deviation(make_log(heading=headings(t, [0.0] * len(t)), target=targets([(0, 0)])))
    assert s.gaps == gaps and s.nominal_interval_s == pytest.approx(0.1)


def test_unscorable_runs_name_the_file() -> None:
    h = headings([1.0, 2.0], [5.0, 6.0])
    with pytest.raises(MetricsError, match=r"run\.bag: no target heading"):
        heading_deviation(make_log(heading=h))
    with pytest.raises(MetricsError, match="no compass heading"):
        heading_deviation(make_log(target=targets([(0.0, 0.0)])))
    # Every reading precedes the only target and nothing covers them.
    with pytest.raises(MetricsError, match="no compass reading has a target"):
        heading_deviation(make_log(heading=h, target=targets([(5.0, 0.0)])))
