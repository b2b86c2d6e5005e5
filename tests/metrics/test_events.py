"""Mission events on hand-built logs (every time worked out by hand) and on a real replay."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from uuvlab.logs.model import MissionLog
from uuvlab.logs.open import open_log
from uuvlab.metrics.events import Event, EventSet, flag_spans, mission_events
from uuvlab.onboard import ControllerConfig
from uuvlab.replay.api import replay
from uuvlab.replay.comparison import Divergence

from .helpers import headings, make_log, table, targets

CASE1 = Path(__file__).resolve().parents[2] / "datasets" / "paper" / "case-1.bag"


def _plans(rows: list[tuple[float, str]]) -> pd.DataFrame:
    return table("plan", [{"t_s": t, "status": s, "alpha3_deg": 0.0} for t, s in rows])


def _thrusts(rows: list[tuple[float, bool, bool]]) -> pd.DataFrame:
    return table("thrusters", [{"t_s": t, "saturated": s, "yaw_saturated": y} for t, s, y in rows])


def test_target_changes_skip_repeats_and_the_configured_initial_target() -> None:
    cfg = ControllerConfig.from_dict({"initial_target_heading_deg": 10.0})
    # 10 at t=0 repeats the config's initial target (no event); 20 at 5 s is one; 20 again at 6 s is not; 30 at 8 s.
    log = make_log(config=cfg, target=targets([(0.0, 10.0), (5.0, 20.0), (6.0, 20.0), (8.0, 30.0)]))
    ev = mission_events(log).of_kind("target")
    assert [(e.start_s, e.label, e.detail) for e in ev] == [
        (5.0, "target 20 deg", "from 10 deg"),
        (8.0, "target 30 deg", "from 20 deg"),
    ]
    assert all(not e.is_span for e in ev)
    # without a config the first target is where the mission starts, not a change
    first = mission_events(make_log(target=targets([(0.0, 10.0), (3.0, 40.0)]))).of_kind("target")
    assert [(e.start_s, e.detail) for e in first] == [(3.0, "from 10 deg")]


def test_status_spans_run_to_the_next_plan_of_another_status() -> None:
    plans = _plans(
        [(0.0, "OK"), (0.1, "ONE_SIDE"), (0.2, "ONE_SIDE"), (0.3, "OK"), (0.4, "NO_WALLS"), (0.5, "NO_WALLS")]
    )
    ev = mission_events(make_log(plan=plans)).of_kind("status")
    # ONE_SIDE from 0.1 until the OK plan at 0.3; NO_WALLS from 0.4 to the last plan (0.5)
    assert [(e.label, e.start_s, e.end_s, e.detail) for e in ev] == [
        ("ONE_SIDE", 0.1, 0.3, "2 messages"),
        ("NO_WALLS", 0.4, 0.5, "2 messages"),
    ]


def test_saturation_spans_yaw_saturated_apart() -> None:
    thr = _thrusts(
        [(1.0, False, False), (1.1, True, False), (1.2, True, True), (1.3, False, False), (1.4, True, False)]
    )
    ev = mission_events(make_log(thrusters=thr)).of_kind("saturation")
    assert [(e.label, e.start_s, e.end_s) for e in ev] == [
        ("saturated", 1.1, 1.2),
        ("yaw saturated", 1.2, 1.3),
        ("saturated", 1.4, 1.4),  # the last command: an instant-long span
    ]


def test_gaps_in_compass_and_plans() -> None:
    t = [0.0, 0.1, 0.2, 0.3, 1.3, 1.4, 1.5]  # median interval 0.1 s; 0.3 -> 1.3 is 10 times it
    log = make_log(heading=headings(t, [0.0] * len(t)), plan=_plans([(x, "OK") for x in (0.0, 0.2, 0.4, 0.6, 0.8)]))
    ev = mission_events(log).of_kind("gap")
    assert len(ev) == 1
    assert (ev[0].label, ev[0].start_s, ev[0].end_s) == ("no compass", 0.3, pytest.approx(1.3))
    assert ev[0].detail == "1 s without compass (typical 0.1 s)"


class _WithModes(MissionLog):
    """A hand-built log with a modes table, as an ArduSub log has (``MissionLog.modes``)."""

    def __init__(self, base: MissionLog, modes: pd.DataFrame) -> None:
        super().__init__(base.meta, base.tables, base.issues, base.config_json, base.signal_map)
        self._given_modes = modes

    @property
    def modes(self) -> pd.DataFrame:
        return self._given_modes


def test_modes_window_divergence_and_order() -> None:
    base = make_log(target=targets([(0.0, 80.0), (2.0, 90.0)]))
    log = _WithModes(base, pd.DataFrame({"t_s": [0.0, 3.0, 4.0], "mode": ["MANUAL", "ALT_HOLD", "ALT_HOLD"]}))
    div = Divergence("control", "yaw_moment_nm", 2.5, 2_500_000_000, 1.0, 1.5, 7, "compass #7")
    es = mission_events(log, window=(1.0, 5.0), divergence=div)
    assert [(e.kind, e.start_s) for e in es.events] == [
        ("mode", 0.0),
        ("window", 1.0),
        ("target", 2.0),
        ("divergence", 2.5),
        ("mode", 3.0),
    ]
    assert es.first("window") == Event("window", "evaluation window", 1.0, 5.0)
    assert es.first("divergence").label == "first divergence: control.yaw_moment_nm"
    assert es.kinds() == ("target", "mode", "window", "divergence")
    # an empty window (never arrived) gives no span
    assert mission_events(log, window=(None, None)).first("window") is None


def test_flag_spans_of_labels() -> None:
    t = np.array([0.0, 1.0, 2.0, 3.0])
    spans = flag_spans(t, np.array(["", "a", "a", "b"]), "status")
    assert [(s.label, s.start_s, s.end_s) for s in spans] == [("a", 1.0, 3.0), ("b", 3.0, 3.0)]
    assert flag_spans(t[:0], np.array([], dtype=str), "status") == ()


def test_issues_are_notes_and_results_serialise() -> None:
    from uuvlab.logs.issues import LogIssue

    log = make_log(target=targets([(0.0, 1.0), (0.0, 5.0)]))
    log.issues.append(LogIssue("gap", "1 gap(s) in log time", "/heading/plan"))
    es = mission_events(log)
    assert es.notes == ("gap [/heading/plan]: 1 gap(s) in log time",)
    frame = es.to_pandas()
    assert list(frame.columns) == ["kind", "label", "start_s", "end_s", "detail"]
    assert frame.to_dict("records") == [
        {"kind": "target", "label": "target 5 deg", "start_s": 0.0, "end_s": None, "detail": "from 1 deg"}
    ]
    assert es.to_dict()["events"][0]["label"] == "target 5 deg"
    assert EventSet("x", ()).to_pandas().empty


def test_first_divergence_of_a_real_replay_is_the_first_control_with_an_error(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("UUVLAB_CACHE_DIR", str(tmp_path))
    log = open_log(CASE1)
    result = replay(log, overrides={"pid.kp": 0.6})
    ev = mission_events(log, divergence=result.first_divergence).first("divergence")
    assert ev is not None
    # a new kp changes the command exactly where the PID first sees a non-zero error (plans do not use kp)
    control = log.control.sort_values("seq")
    first_error_t = float(control.loc[control["error_deg"] != 0.0, "t_s"].iloc[0])
    assert ev.start_s == pytest.approx(first_error_t)
    assert ev.label.startswith("first divergence: control.")


def test_mode_changes_of_a_real_ardusub_log(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("UUVLAB_CACHE_DIR", str(tmp_path))
    log = open_log(Path(__file__).resolve().parents[2] / "tests" / "data" / "ardusub" / "small.BIN")
    modes = log.modes
    ev = mission_events(log).of_kind("mode")
    # one event per change of mode name (a repeated MODE message is no change), at its time
    changed = modes[modes["mode"] != modes["mode"].shift()]
    assert [(e.label, e.start_s) for e in ev] == list(zip(changed["mode"], changed["t_s"]))
    assert ev and all(not e.is_span for e in ev)


def test_a_wandering_target_is_no_change_until_it_has_moved_a_degree() -> None:
    # hundredths of a degree (an ArduSub heading-hold target) are no change; 0.4 + 0.4 + 0.3 from 10 deg is
    # 1.1 deg from the last reported target at 2 s; across north, 359.5 -> 0.6 is a 1.1 deg move
    pairs = [(0.0, 10.0), (0.5, 10.01), (1.0, 10.4), (1.5, 10.8), (2.0, 11.1), (3.0, 359.5), (4.0, 0.6)]
    ev = mission_events(make_log(target=targets(pairs))).of_kind("target")
    assert [(e.start_s, e.detail) for e in ev] == [
        (2.0, "from 10 deg"),
        (3.0, "from 11.1 deg"),
        (4.0, "from 359.5 deg"),
    ]
