"""The figure groups one by one, on hand-built arrays and tables (expectations in the comments)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from uuvlab.metrics.figures import (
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

from .helpers import table


def test_settle_time() -> None:
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    # Last time outside 5 deg is t=2 (6 deg): settled from the next sample, t=3.
    assert settle_time(t, np.array([6.0, 4.0, -6.0, 3.0, 1.0]), 5.0) == 3.0
    assert settle_time(t, np.array([1.0, 2.0, 3.0, 4.0, 5.0]), 5.0) == 0.0  # on the band is inside
    assert settle_time(t, np.array([1.0, 2.0, 3.0, 4.0, 5.0]), 5.0, strict=True) is None  # ... unless strict
    assert settle_time(t, np.array([1.0, 1.0, 1.0, 1.0, 9.0]), 5.0) is None  # outside at the end: never
    assert settle_time(np.zeros(0), np.zeros(0), 5.0) is None


def test_overshoot_per_stretch_of_constant_target() -> None:
    e = np.array([10.0, 3.0, -4.0, -5.0, 1.0, 2.5, 0.5, 1.0])
    seg = np.array([0, 0, 0, 1, 1, 1, 2, 2])
    # Stretch 0 starts +10: the excursion to the other side is 4. Stretch 1 starts -5: +2.5.
    # Stretch 2 never leaves the 2 deg band: 0. The largest: 4.
    assert overshoot(e, seg, 2.0) == 4.0
    assert overshoot(e[3:6], seg[3:6], 2.0) == 2.5
    assert overshoot(np.array([10.0, 5.0, 1.0]), np.zeros(3, dtype=int), 2.0) == 0.0  # approaches, never crosses


def test_iae_skips_gaps() -> None:
    t = np.array([0.0, 1.0, 2.0, 4.0])
    e = np.array([2.0, -4.0, 0.0, 2.0])
    # Trapezoids: (2+4)/2*1 = 3, (4+0)/2*1 = 2, (0+2)/2*2 = 2 (a gap: left out) -> 5.
    assert iae(t, e, np.array([False, False, True])) == 5.0
    assert iae(t, e, np.zeros(3, dtype=bool)) == 7.0
    assert iae(t[:1], e[:1], np.zeros(0, dtype=bool)) == 0.0


def test_lateral_stats() -> None:
    got = lateral_stats(np.array([0.3, -0.1, 0.05]), 0.1, "lateral")
    # mean 0.25/3; population variance ((0.3-m)^2 + (-0.1-m)^2 + (0.05-m)^2)/3 = 0.0816667/3
    assert got["lateral_mean_m"] == pytest.approx(0.25 / 3)
    assert got["lateral_std_m"] == pytest.approx(math.sqrt(0.0816667 / 3), rel=1e-5)
    assert got["lateral_max_abs_m"] == 0.3 and got["lateral_final_m"] == 0.05 and got["lateral_samples"] == 3
    assert got["lateral_within_band_share"] == pytest.approx(2 / 3)  # -0.1 is on the band: inside
    empty = lateral_stats(np.zeros(0), 0.1, "gt_lateral")
    assert empty == {
        "gt_lateral_mean_m": None,
        "gt_lateral_std_m": None,
        "gt_lateral_max_abs_m": None,
        "gt_lateral_within_band_share": None,
        "gt_lateral_final_m": None,
        "gt_lateral_samples": 0,
    }


def test_in_span() -> None:
    frame = pd.DataFrame({"t_s": [0.0, 1.0, 2.0, 3.0], "v": [1, 2, 3, 4]})
    assert in_span(frame, 1.0, 2.0)["v"].tolist() == [2, 3]
    assert in_span(frame, None, None).empty and list(in_span(frame, None, None).columns) == ["t_s", "v"]


def test_alpha3_history_and_summary() -> None:
    plans = table(
        "plan",
        [
            {"t_s": 3.0, "alpha3_deg": 0.5, "status": "OK"},
            {"t_s": 1.0, "alpha3_deg": 12.0, "status": "ONE_SIDE"},
            {"t_s": 2.0, "alpha3_deg": 30.0, "status": "NO_WALLS"},  # no walls: alpha3 means nothing
            {"t_s": 2.5, "alpha3_deg": math.nan, "status": "OK"},
            {"t_s": 4.0, "alpha3_deg": -0.9, "status": "OK"},
        ],
    )
    hist = alpha3_history(plans)
    assert hist["t_s"].tolist() == [1.0, 3.0, 4.0] and hist["alpha3_deg"].tolist() == [12.0, 0.5, -0.9]
    # First 12; |alpha3| < 1 for good from t=3.
    assert alpha3_summary(hist) == (12.0, 3.0)
    assert alpha3_summary(alpha3_history(table("plan"))) == (None, None)


def test_saturation() -> None:
    thr = table(
        "thrusters",
        [
            {"t_s": float(i), "saturated": s, "yaw_saturated": y}
            for i, (s, y) in enumerate([(1, 1), (0, 1), (0, 0), (0, 0)])
        ],
    )
    assert saturation(thr) == {"thruster_samples": 4, "saturation_share": 0.25, "yaw_saturation_share": 0.5}
    assert saturation(table("thrusters")) == {
        "thruster_samples": 0,
        "saturation_share": None,
        "yaw_saturation_share": None,
    }


def test_sonar_validity_per_probe() -> None:
    rng = table(
        "ranges",
        [
            {"t_s": 1.0, "probe": "bow_left", "range_m": 5.0, "min_range_m": 0.3, "max_range_m": 5.0},
            {"t_s": 2.0, "probe": "bow_left", "range_m": math.inf, "min_range_m": 0.3, "max_range_m": 5.0},
            {"t_s": 3.0, "probe": "bow_left", "range_m": 0.2, "min_range_m": 0.3, "max_range_m": 5.0},
        ],
    )
    got = sonar_validity(rng)
    # 5.0 on the max is valid; inf and below-min are not: 1/3. Probes without readings: None.
    assert got["sonar_valid_share_bow_left"] == pytest.approx(1 / 3)
    assert got["sonar_valid_share_bow_right"] is None and len(got) == 4
    assert set(sonar_validity(table("ranges")).values()) == {None}
