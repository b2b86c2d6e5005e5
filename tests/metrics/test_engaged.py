"""Table 6 only where a heading controller was engaged, and NOT EVALUATED where none was (issue 23).

Each case is a log written for it: ArduSub DataFlash logs by hand (flown in MANUAL; in ALT_HOLD
with a MANUAL stretch), an own-vehicle log whose node goes silent, a tracking reference, and the
windows too short to judge (H8 of issue 26). Expectations are computed apart with numpy over the
readings that should count.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.logs.test_ardupilot_files import att, dataflash_bytes, rcou, record
from uuvlab.logs import open_log
from uuvlab.metrics import ScoreSettings, Window, score_run
from uuvlab.metrics.windows import is_tracking

from .helpers import headings, make_log, table, targets

T0_US = 5_000_000
#: ArduSub's mode numbers (MODE.ModeNum)
ALT_HOLD, MANUAL = 2, 19


def _deviation(k: np.ndarray) -> np.ndarray:
    """A deviation that is not symmetric (mean and std both say something), in whole centidegrees."""
    return np.round(1.5 * np.sin(0.7 * k) + 0.4, 2)


def _bin(path: Path, modes: list[tuple[int, int]], n: int = 200) -> tuple[Path, np.ndarray, np.ndarray]:
    """A 10 Hz DataFlash log: DesYaw 90, Yaw 90 + deviation; ``modes`` = (TimeUS, ModeNum) records.

    Returns the path, the readings' TimeUS and their deviations (deg)."""
    recs = [record("MODE", t, m, m, 1) for t, m in modes]
    k = np.arange(n)
    t_us = T0_US + k * 100_000
    e = _deviation(k)
    for ti, ei in zip(t_us.tolist(), e.tolist()):
        recs.append(att(ti, 90.0, 90.0 + ei))
        recs.append(rcou(ti + 20, 1500, 1600, 1400, 1500))
    recs.sort(key=lambda r: int.from_bytes(r[3:11], "little"))  # in time order, as ArduPilot writes
    path.write_bytes(dataflash_bytes(recs))
    return path, t_us, e


def test_a_dataflash_log_flown_in_manual_is_not_evaluated(tmp_path: Path) -> None:
    path, _, _ = _bin(tmp_path / "manual.BIN", [(T0_US - 500, MANUAL)])
    s = score_run(open_log(path, cache=False), window=Window.whole())
    assert not s.evaluated and not s.passed and s.figures["passed"] is None
    reason = s.figures["not_evaluated_reason"]
    assert reason.startswith("no heading controller engaged anywhere in the log") and "MANUAL" in reason
    # no Table 6 beside NOT EVALUATED, and no failure sentence either: it did not fail, it was not judged
    assert s.std_deviation_deg is None and s.max_abs_deviation_deg is None and s.failures == ()
    assert s.settling_time_s is None and s.overshoot_deg is None
    assert s.engaged_samples == 0 and s.heading_samples == 200
    assert [e.label.split(" ")[0] for e in s.excluded] == ["MANUAL"]


def test_alt_hold_is_scored_and_a_manual_stretch_left_out_and_named(tmp_path: Path) -> None:
    """ALT_HOLD from the start, MANUAL from 8.05 s to 14.05 s after the first reading, ALT_HOLD again."""
    modes = [(T0_US - 500, ALT_HOLD), (T0_US + 8_050_000, MANUAL), (T0_US + 14_050_000, ALT_HOLD)]
    path, t_us, e = _bin(tmp_path / "hold.BIN", modes)
    s = score_run(open_log(path, cache=False), window=Window.whole())
    # by hand: the readings from 8.1 s to 14.0 s after the first are MANUAL (60 of them)
    rel = (t_us - T0_US) / 1e6
    manual = (rel > 8.05) & (rel < 14.05)
    assert manual.sum() == 60
    kept = e[~manual]
    assert s.evaluated and s.window_samples == s.engaged_samples == 140
    assert s.max_abs_deviation_deg == pytest.approx(np.abs(kept).max(), abs=1e-9)
    assert s.mean_deviation_deg == pytest.approx(kept.mean(), abs=1e-9)
    assert s.std_deviation_deg == pytest.approx(kept.std(ddof=0), abs=1e-9)
    assert s.std_deviation_deg != pytest.approx(e.std(ddof=0), abs=1e-6)  # the MANUAL stretch would change it
    (gone,) = s.excluded
    assert gone.label == "MANUAL (the pilot's sticks go straight to the motors)" and gone.detail == "60 readings"
    assert "MANUAL" in s.figures["excluded_spans"]
    (stored,) = s.to_dict()["excluded"]
    assert stored["why"] == gone.label and stored["readings"] == "60 readings" and stored["start_s"] == gone.start_s
    assert any(n.startswith("Left out (no heading controller engaged): MANUAL") for n in s.evaluation_notes())
    # the IAE bridges no excluded stretch: the trapezoids of the two ALT_HOLD stretches only
    dt = 0.1
    a = np.abs(e)
    pieces = 0.5 * (a[1:] + a[:-1]) * dt
    pair = ~manual[:-1] & ~manual[1:]
    assert s.iae_deg_s == pytest.approx(pieces[pair].sum(), rel=1e-6)


def test_readings_before_the_first_mode_record_are_left_out(tmp_path: Path) -> None:
    # the MODE record comes 5.05 s in: the first 51 readings have no known mode
    path, t_us, e = _bin(tmp_path / "late.BIN", [(T0_US + 5_050_000, ALT_HOLD)])
    s = score_run(open_log(path, cache=False), window=Window.whole())
    assert s.engaged_samples == 149 and s.excluded[0].label.startswith("flight mode unknown")
    assert s.std_deviation_deg == pytest.approx(e[51:].std(ddof=0), abs=1e-9)


def _own_log_with_a_silent_node():
    """20 s at 10 Hz, target 0; the node answers each reading 50 ms later, except from 8.0 s to 11.9 s."""
    k = np.arange(200)
    t = k / 10.0
    e = _deviation(k)
    e[(t >= 8.0) & (t < 12.0)] += 25.0  # the vehicle drifts while nothing controls it
    answered = (t < 8.0) | (t >= 12.0)
    control = table("control", [{"t_s": float(ti) + 0.05} for ti in t[answered]])
    return make_log(heading=headings(t, e % 360.0), target=targets([(0.0, 0.0)]), control=control), t, e


def test_an_own_log_leaves_out_where_the_node_was_silent() -> None:
    log, t, e = _own_log_with_a_silent_node()
    s = score_run(log, window=Window.whole())
    # by hand: the last answer before the silence is at 7.95 s; a reading more than 0.5 s after it,
    # with readings unanswered before it, is silent: 8.5 s .. 12.0 s (the answer to 12.0 comes at 12.05)
    silent = (t >= 8.45) & (t <= 12.0)
    assert silent.sum() == 36
    kept = e[~silent]
    assert s.evaluated and s.engaged_samples == 164
    assert s.std_deviation_deg == pytest.approx(kept.std(ddof=0), abs=1e-9)
    assert s.max_abs_deviation_deg == pytest.approx(np.abs(kept).max(), abs=1e-9)
    (gone,) = s.excluded
    assert gone.label == "node silent (no command for over 0.5 s)"
    assert (gone.start_s, gone.end_s, gone.detail) == (pytest.approx(8.5), pytest.approx(12.1), "36 readings")


def test_readings_before_the_first_target_are_named() -> None:
    t = np.arange(50) / 10.0
    log = make_log(heading=headings(t, np.zeros(50)), target=targets([(1.05, 0.0)]))
    s = score_run(log, window=Window.whole())
    assert s.untargeted_samples == 11 and s.excluded[0].label == "no target yet"
    assert s.excluded[0].detail == "11 readings" and s.window_samples == 39


def test_a_tracking_reference_takes_the_whole_log_with_a_note() -> None:
    """A helix: the target turns 0.5 deg per reading; the first 5 readings are 10 deg off (an arrival
    window would start after them)."""
    k = np.arange(120)
    t = k / 10.0
    target = (30.0 + 0.5 * k) % 360.0
    e = _deviation(k)
    e[:5] = 10.0
    log = make_log(heading=headings(t, (target + e) % 360.0), target=targets(zip(t, target)))
    assert is_tracking(target)
    s = score_run(log)  # the default window: arrival
    assert s.evaluated and s.window_samples == 120 and s.window_start_s == 0.0
    assert s.std_deviation_deg == pytest.approx(e.std(ddof=0), abs=1e-9)
    assert "tracking reference" in s.figures["window_note"] and "whole log" in s.figures["window_note"]
    # a constant target with a wandering hundredth (ArduSub's DesYaw) is no tracking reference
    assert not is_tracking(90.0 + 0.01 * (k % 3))


def _steady_log():
    k = np.arange(100)
    return make_log(heading=headings(k / 10.0, _deviation(k) % 360.0), target=targets([(0.0, 0.0)]))


def test_a_one_reading_window_is_not_evaluated_h8() -> None:
    """H8 (issue 26): ``--window interval:0:0`` held one reading and gave PASS with std 0."""
    s = score_run(_steady_log(), window=Window.parse("interval:0:0"))
    assert not s.evaluated and s.figures["passed"] is None and s.std_deviation_deg is None
    assert s.figures["not_evaluated_reason"] == (
        "the window holds 1 reading over 0 s: Table 6 needs at least 10 readings over 1 s "
        "(a longer window, e.g. --window whole)"
    )
    # 10 readings over 0.9 s: still under the 1 s minimum; 11 over 1.0 s: evaluated
    assert not score_run(_steady_log(), window=Window.interval(0.0, 0.95)).evaluated
    assert score_run(_steady_log(), window=Window.interval(0.0, 1.05)).evaluated
    # the minimum is a setting
    lax = ScoreSettings(window=Window.parse("interval:0:0"), min_window_samples=1, min_window_duration_s=0.0)
    assert score_run(_steady_log(), settings=lax).evaluated


def test_an_empty_window_says_why_and_what_to_do() -> None:
    past = score_run(_steady_log(), window=Window.interval(50, 60))
    assert not past.evaluated
    assert past.figures["not_evaluated_reason"] == (
        "the window (t = 50 .. 60 s) holds no reading with a heading controller engaged "
        "(those are at t = 0.0 .. 9.9 s): --window whole scores them all"
    )
    # an arrival that never comes is a FAIL (the heading never got to the target), with its reason
    k = np.arange(100)
    off = make_log(heading=headings(k / 10.0, np.full(100, 30.0)), target=targets([(0.0, 0.0)]))
    never = score_run(off)
    assert never.evaluated and not never.passed and never.window_samples == 0
    assert never.failures == (
        "evaluation window is empty: the heading never came within the band of the target "
        "(--window whole scores every reading)",
    )


def test_a_mode_number_that_is_no_number_holds_no_heading() -> None:
    """H14 of issue 26 (a MODE record with ModeNum NaN or inf) reached the scorer once it read
    modes: such a mode is named, not raised on, and holds no heading."""
    from uuvlab.logs.ardusub import holds_heading, mode_name

    assert mode_name(float("nan")) == mode_name(float("inf")) == mode_name(2.5) == "MODE_invalid"
    assert mode_name(2.0) == "ALT_HOLD" and mode_name(77) == "MODE_77"
    assert holds_heading("MODE_invalid") == (False, "a mode uuvlab does not know: its heading control is unknown")
