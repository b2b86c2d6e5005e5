"""score_run against hand-computed cases (expectations worked out in the comments)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from uuvlab.metrics import FIGURE_NAMES, ScoreSettings, SettingsError, Thresholds, Window, score_run

from .helpers import headings, make_log, table, targets

#: The hand-computed series here are a few readings long, shorter than the default minimum window
#: (10 readings over 1 s) on purpose: the arithmetic is the point, so the minimum is lowered.
SHORT = ScoreSettings(min_window_samples=1, min_window_duration_s=0.0)


def test_known_series_table6_figures():
    # Deviations 4, -2, 1, 3, 0 (358 is -2 from 0): max 4, mean 6/5 = 1.2,
    # population variance (2.8^2 + 3.2^2 + 0.2^2 + 1.8^2 + 1.2^2) / 5 = 22.8 / 5 = 4.56.
    log = make_log(heading=headings([0.1, 0.2, 0.3, 0.4, 0.5], [4, 358, 1, 3, 0]), target=targets([(0.0, 0.0)]))
    s = score_run(log, settings=SHORT, window=Window.whole())
    assert s.max_abs_deviation_deg == pytest.approx(4.0)
    assert s.mean_deviation_deg == pytest.approx(1.2)
    assert s.std_deviation_deg == pytest.approx(math.sqrt(4.56))
    # RMS: sqrt((16 + 4 + 1 + 9 + 0) / 5) = sqrt(6)
    assert s.rms_deviation_deg == pytest.approx(math.sqrt(6.0))
    # IAE trapezoid, dt 0.1: 0.05 * ((4+2) + (2+1) + (1+3) + (3+0)) = 0.05 * 16 = 0.8
    assert s.iae_deg_s == pytest.approx(0.8)
    # |e| <= 2: -2, 1, 0 -> 3/5; |e| <= 5: all.
    assert s.within_2deg_share == pytest.approx(0.6)
    assert s.within_5deg_share == pytest.approx(1.0)
    assert s.window_samples == 5 and s.passed  # std 2.135 <= 3


def test_nan_and_gaps_in_heading():
    # 10 Hz readings from 0.1 to 2.0 s; readings 0.5 and 0.6 are NaN, 1.1..1.5 are missing.
    t = [round(0.1 * k, 1) for k in range(1, 21)]
    t = [x for x in t if not (1.05 < x < 1.55)]
    h = [np.nan if x in (0.5, 0.6) else 1.0 for x in t]
    log = make_log(heading=headings(t, h), target=targets([(0.0, 0.0)]))
    s = score_run(log, settings=SHORT, window=Window.whole())
    assert s.nan_samples == 2
    assert s.heading_samples == len(t) - 2 == 13
    # Kept intervals: 0.1 s nominal; 0.4 -> 0.7 (0.3 s) is 3x nominal, not more: not a gap;
    # 1.0 -> 1.6 (0.6 s) is a gap.
    assert s.gap_count == 1
    assert s.gaps[0].start_s == pytest.approx(1.0) and s.gaps[0].duration_s == pytest.approx(0.6)
    # IAE of |e| = 1 over time, without the gap: (2.0 - 0.1) - 0.6 = 1.3 deg s
    assert s.iae_deg_s == pytest.approx(1.3)
    assert s.std_deviation_deg == pytest.approx(0.0)


def test_arrival_window_settling_and_overshoot():
    # Deviation: 10, 6, 3, 1.5 (first within 2 deg at t=4), -3 (overshoot), -1, 0.5, 0
    e = [10, 6, 3, 1.5, -3, -1, 0.5, 0]
    t = [1, 2, 3, 4, 5, 6, 7, 8]
    log = make_log(heading=headings(t, [100 + x for x in e]), target=targets([(0.0, 100.0)]))
    s = score_run(log, settings=SHORT)
    assert s.window_start_s == 4.0 and s.window_end_s == 8.0 and s.window_samples == 5
    w = np.array([1.5, -3, -1, 0.5, 0])
    assert s.max_abs_deviation_deg == pytest.approx(3.0)
    assert s.mean_deviation_deg == pytest.approx(w.mean())
    assert s.std_deviation_deg == pytest.approx(math.sqrt(((w - w.mean()) ** 2).mean()))
    # |e| <= 5 from t=3 on (3, 1.5, -3, ...); at t=2 it is 6.
    assert s.settling_time_s == 3.0
    # First out-of-band error is +10, the largest excursion to the other side is -3.
    assert s.overshoot_deg == pytest.approx(3.0)


def test_run_that_never_settles_or_arrives():
    e = [8, -7, 9, -6, 7]
    log = make_log(heading=headings([1, 2, 3, 4, 5], [x % 360 for x in e]), target=targets([(0.0, 0.0)]))
    s = score_run(log, settings=SHORT)
    assert s.settling_time_s is None
    assert s.window_samples == 0 and s.window_start_s is None
    assert s.max_abs_deviation_deg is None and s.std_deviation_deg is None
    assert not s.passed and "window is empty" in s.failures[0]
    # The whole-run window still gives figures; 7 at the end is outside 5 deg: never settles.
    w = score_run(log, settings=SHORT, window=Window.whole())
    assert w.max_abs_deviation_deg == pytest.approx(9.0) and w.settling_time_s is None


def test_window_from_time_and_interval():
    t = list(range(31))
    e = [20.0 if x < 20 else (1.0 if x % 2 else -1.0) for x in t]
    log = make_log(heading=headings(t, [x % 360 for x in e]), target=targets([(0.0, 0.0)]))
    s = score_run(log, settings=SHORT, window=Window.from_time(20))
    # t = 20..30: 11 samples, -1 at even t (6 of them), +1 at odd (5): mean -1/11
    assert s.window_samples == 11 and s.mean_deviation_deg == pytest.approx(-1 / 11)
    assert s.max_abs_deviation_deg == pytest.approx(1.0)
    iv = score_run(log, settings=SHORT, window=Window.interval(21, 22))
    assert iv.window_samples == 2 and iv.mean_deviation_deg == pytest.approx(0.0)
    assert iv.std_deviation_deg == pytest.approx(1.0)


def test_alpha3_lateral_saturation_and_sonar_validity():
    h = headings([1, 2, 3, 4], [0, 0, 0, 0])
    plans = table(
        "plan",
        [
            {"t_s": 0.5, "alpha3_deg": 25.0, "lateral_offset_m": -1.0, "status": "OK", "target_heading_deg": 0.0},
            {"t_s": 1.5, "alpha3_deg": 0.5, "lateral_offset_m": 0.3, "status": "OK", "target_heading_deg": 0.0},
            {"t_s": 2.5, "alpha3_deg": 1.2, "lateral_offset_m": 0.05, "status": "ONE_SIDE", "target_heading_deg": 0.0},
            {"t_s": 3.0, "alpha3_deg": 40.0, "lateral_offset_m": 5.0, "status": "NO_WALLS", "target_heading_deg": 0.0},
            {"t_s": 3.5, "alpha3_deg": -0.5, "lateral_offset_m": -0.05, "status": "OK", "target_heading_deg": 0.0},
        ],
    )
    gt = table("ground_truth", [{"t_s": x, "lateral_offset_m": v} for x, v in [(0.5, 2.0), (1.0, 0.2), (4.0, 0.0)]])
    thr = table(
        "thrusters",
        [
            {"t_s": x, "saturated": sat, "yaw_saturated": ys, "scale": 1.0}
            for x, sat, ys in [(1, True, False), (2, True, True), (3, False, False), (4, False, False)]
        ],
    )
    rng = table(
        "ranges",
        [
            {"t_s": 1, "probe": "bow_right", "range_m": 3.0, "min_range_m": 0.2, "max_range_m": 10.0},
            {"t_s": 2, "probe": "bow_right", "range_m": 12.0, "min_range_m": 0.2, "max_range_m": 10.0},
            {"t_s": 3, "probe": "bow_right", "range_m": np.nan, "min_range_m": 0.2, "max_range_m": 10.0},
            {"t_s": 4, "probe": "bow_right", "range_m": 0.2, "min_range_m": 0.2, "max_range_m": 10.0},
            {"t_s": 1, "probe": "stern_left", "range_m": 0.1, "min_range_m": 0.2, "max_range_m": 10.0},
        ],
    )
    s = score_run(
        make_log(heading=h, target=targets([(0, 0)]), plan=plans, ground_truth=gt, thrusters=thr, ranges=rng),
        settings=SHORT,
    )
    # alpha3 of OK/ONE_SIDE plans: 25, 0.5, 1.2, -0.5 -> initial 25, under 1 deg for good from t=3.5.
    assert s.alpha3_initial_deg == 25.0 and s.alpha3_settle_time_s == 3.5 and s.alpha3_samples == 4
    # Window: arrival at t=1 (deviation 0) to t=4; plans in it with good status: 0.3, 0.05, -0.05
    assert s.lateral_samples == 3
    assert s.lateral_mean_m == pytest.approx(0.1)
    assert s.lateral_max_abs_m == pytest.approx(0.3)
    assert s.lateral_within_band_share == pytest.approx(2 / 3)
    assert s.lateral_final_m == pytest.approx(-0.05)
    # Ground truth in the window: 0.2 (t=1) and 0.0 (t=4)
    assert s.gt_lateral_samples == 2 and s.gt_lateral_mean_m == pytest.approx(0.1)
    assert s.gt_lateral_within_band_share == pytest.approx(0.5)
    assert s.saturation_share == pytest.approx(0.5) and s.yaw_saturation_share == pytest.approx(0.25)
    # bow_right: 3.0 valid, 12 over max, NaN, 0.2 at min (valid) -> 2/4; stern_left 0.1 < min -> 0
    assert s.sonar_valid_share_bow_right == pytest.approx(0.5)
    assert s.sonar_valid_share_stern_left == pytest.approx(0.0)
    assert s.sonar_valid_share_bow_left is None


def test_thresholds_and_serialization():
    # Deviations alternate +4 / -4: std 4 > 3 -> fails the paper's reference; passes with 5.
    e = [0, 4, -4, 4, -4]
    log = make_log(heading=headings([1, 2, 3, 4, 5], [x % 360 for x in e]), target=targets([(0, 0)]))
    w = Window.interval(2, 5)
    s = score_run(log, settings=SHORT, window=w)
    assert s.std_deviation_deg == pytest.approx(4.0) and not s.passed
    assert "std deviation" in s.failures[0]
    assert score_run(log, settings=SHORT, window=w, thresholds=Thresholds(max_std_deviation_deg=5.0)).passed
    assert not score_run(
        log, settings=SHORT, window=w, thresholds=Thresholds(max_std_deviation_deg=5.0, max_abs_deviation_deg=3.5)
    ).passed
    d = s.to_dict()
    text = json.dumps(d, allow_nan=False)
    assert json.loads(text)["std_deviation_deg"] == pytest.approx(4.0)
    assert d["series"]["deviation"]["samples"] == 5 and d["passed"] is False
    row = s.to_pandas()
    assert len(row) == 1 and row.loc[0, "std_deviation_deg"] == pytest.approx(4.0)
    dev = s.to_pandas("deviation")
    assert dev["in_window"].tolist() == [False, True, True, True, True]
    with pytest.raises(SettingsError, match="scored without replay"):
        s.to_pandas("rerun_alpha3")
    with pytest.raises(SettingsError, match="unknown table"):
        s.to_pandas("plans")


def test_every_figure_in_report_order_and_the_log_meta() -> None:
    # Target 10 then 350 (one change); the log's meta gives path, digest and duration.
    log = make_log(
        heading=headings([1.0, 2.0, 3.0, 4.0], [10.0, 11.0, 349.0, 350.0]),
        target=targets([(0.0, 10.0), (2.5, 350.0)]),
        path="/data/bend.mcap",
        duration_s=4.5,
    )
    s = score_run(log, settings=SHORT, window=Window.whole())
    assert tuple(s.figures) == FIGURE_NAMES
    assert (s.path, s.sha256, s.duration_s) == ("/data/bend.mcap", "ab" * 32, 4.5)
    assert s.target_changes == 1 and s.target_source == "topic"
    # No plans, thrusters, sonar or ground truth: those figures are None (counts 0), not errors.
    assert s.alpha3_initial_deg is None and s.alpha3_samples == 0 and s.lateral_samples == 0
    assert s.saturation_share is None and s.thruster_samples == 0 and s.sonar_valid_share_bow_right is None
    assert s.replay_verdict is None and s.rerun_alpha3 is None


def test_given_rerun_plans_are_scored_without_a_replay() -> None:
    h = headings([1.0, 2.0], [0.0, 0.0])
    plans = table(
        "plan",
        [
            {"t_s": 0.5, "alpha3_deg": 8.0, "status": "OK", "target_heading_deg": 0.0},
            {"t_s": 1.5, "alpha3_deg": 0.2, "status": "OK", "target_heading_deg": 0.0},
        ],
    )
    s = score_run(make_log(heading=h, target=targets([(0, 0)])), settings=SHORT, rerun_plan=plans)
    assert (s.rerun_alpha3_initial_deg, s.rerun_alpha3_settle_time_s) == (8.0, 1.5)
    assert s.alpha3_initial_deg is None and s.replay_verdict is None


def test_rerun_alpha3_through_replay(tmp_path):
    # A real simulated log replays bit for bit: the re-run alpha3 history is the recorded one.
    from uuvlab.logs import open_log
    from uuvlab.logs.writers import write_log
    from uuvlab.sim.runner import simulate
    from uuvlab.sim.scenarios import get_scenario

    path = write_log(simulate(get_scenario("paper-case-1"), duration_s=8.0).records, tmp_path / "r.bag", "ros1")
    log = open_log(path, cache=False)
    same = score_run(log, settings=ScoreSettings(replay=True))
    assert same.replay_verdict == "IDENTICAL"
    assert same.rerun_alpha3["alpha3_deg"].tolist() == same.alpha3["alpha3_deg"].tolist()
    assert same.rerun_alpha3_initial_deg == same.alpha3_initial_deg
    # What-if: a planning distance of 5 m instead of 10 m aims closer, so the first alpha3
    # (same recorded sonar and compass inputs) is larger; the heading figures do not change.
    what_if = score_run(
        log, settings=ScoreSettings(replay=True, replay_overrides=(("planner.planning_distance_m", 5.0),))
    )
    assert what_if.rerun_alpha3_initial_deg > what_if.alpha3_initial_deg > 0
    assert what_if.replay_verdict == "DIVERGED"
    assert what_if.std_deviation_deg == same.std_deviation_deg
