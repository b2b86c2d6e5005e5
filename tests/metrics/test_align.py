"""Alignment of runs on one axis, on hand-built logs (origins worked out by hand) and two datasets."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from uuvlab.logs.open import open_log
from uuvlab.metrics.align import Alignment, align_run, align_runs, arrival_time
from uuvlab.metrics.errors import SettingsError
from uuvlab.metrics.events import mission_events

from .helpers import headings, make_log, table, targets

DATASETS = Path(__file__).resolve().parents[2] / "datasets"


def _approach(path: str, arrive_at: float) -> object:
    """Target 0; the heading comes in from 10 deg and is at 1.5 deg (inside 2 deg) from ``arrive_at`` on."""
    t = np.round(np.arange(0.0, 10.0, 0.5), 3)
    h = np.where(t < arrive_at, 10.0, 1.5)
    return make_log(path=path, heading=headings(t, h), target=targets([(0.0, 0.0)]))


def test_time_alignment_is_the_log_time() -> None:
    axis = align_run(_approach("/a.bag", 3.0), Alignment("time"))
    assert axis.ok and axis.origin_s == 0.0
    assert axis.x([0.0, 2.5]).tolist() == [0.0, 2.5]


def test_arrival_alignment_subtracts_each_runs_arrival() -> None:
    runs = align_runs([_approach("/a.bag", 3.0), _approach("/b.bag", 5.5)], Alignment("arrival"))
    assert [r.origin_s for r in runs.runs] == [3.0, 5.5]
    # t = 6 s is 3 s after a's arrival and 0.5 s after b's
    assert [float(r.x([6.0])[0]) for r in runs.runs] == [3.0, 0.5]
    assert arrival_time(_approach("/c.bag", 3.0), band_deg=20.0) == 0.0  # a wider band: in it from the start


def test_a_run_that_never_arrives_is_kept_with_its_reason() -> None:
    axis = align_run(_approach("/never.bag", 99.0), Alignment("arrival"))
    assert not axis.ok and axis.reason == "the heading never came within 2 deg of the target"
    assert np.isnan(axis.x([1.0, 2.0])).all()
    no_compass = align_run(make_log(target=targets([(0.0, 0.0)])), Alignment("arrival"))
    assert not no_compass.ok and "no compass heading" in no_compass.reason


def test_station_alignment_interpolates_the_ground_truth() -> None:
    gt = table("ground_truth", [{"t_s": t, "station_m": s} for t, s in [(0.0, 0.0), (1.0, 1.0), (2.0, 3.0)]])
    axis = align_run(make_log(ground_truth=gt), Alignment("station"))
    # halfway between 1 s (1 m) and 2 s (3 m) is 2 m; outside the ground truth's span: NaN
    x = axis.x([0.5, 1.5, 2.5])
    assert x[:2].tolist() == [0.5, 2.0] and np.isnan(x[2])
    bare = align_run(make_log(), Alignment("station"))
    assert not bare.ok and "no ground truth" in bare.reason


def test_event_alignment_uses_the_nth_event_of_its_kind() -> None:
    log = make_log(target=targets([(0.0, 0.0), (4.0, 10.0), (7.0, 20.0)]))
    first = align_run(log, Alignment("event"))
    assert first.origin_s == 4.0  # no config: the first target (at 0 s) is the start, not a change
    second = align_run(log, Alignment("event", event_index=1))
    assert second.origin_s == 7.0 and second.x([8.0]).tolist() == [1.0]
    given = mission_events(log, window=(2.0, 9.0))
    assert align_run(log, Alignment("event", event_kind="window"), given).origin_s == 2.0
    none = align_run(log, Alignment("event", event_kind="status"))
    assert not none.ok and none.reason == "no first status event in this run"


def test_bend_datasets_aligned_on_the_bend_and_the_station() -> None:
    bend = open_log(DATASETS / "pool-campaign" / "13-bend.mcap")
    case1 = open_log(DATASETS / "paper" / "case-1.bag")
    by_event = align_runs([bend, case1], Alignment("event"))
    # the bend run's target steps from 0 to 5 deg at 31.05 s (its first change; 0 is the initial target)
    assert by_event.runs[0].origin_s == pytest.approx(31.05)
    assert not by_event.runs[1].ok  # case 1 holds one target all along
    by_station = align_runs([bend, case1], Alignment("station"))
    assert all(r.ok for r in by_station.runs)
    gt = bend.ground_truth
    assert by_station.runs[0].x([gt["t_s"].iloc[100]])[0] == pytest.approx(gt["station_m"].iloc[100])
    frame = by_event.to_pandas()
    assert list(frame.columns) == ["path", "mode", "aligned", "origin_s", "reason"]
    assert frame["aligned"].tolist() == [True, False]
    assert by_event.to_dict()["alignment"]["mode"] == "event"


def test_bad_alignments_refused() -> None:
    with pytest.raises(SettingsError, match="unknown mode 'speed'"):
        Alignment("speed")
    with pytest.raises(SettingsError, match="event_kind"):
        Alignment("event", event_kind="bend")
    with pytest.raises(SettingsError, match="2 event sets for 1 runs"):
        align_runs([make_log()], Alignment(), [None, None])
    assert Alignment("arrival").x_title == "time since arrival within 2 deg (s)"
    assert Alignment("event").describe() == "aligned by time since first target change"
