"""The event-driven controller: frames, stamps, determinism."""

from __future__ import annotations

import math
import random

import pytest

from uuvlab.onboard import PROBES, ControllerConfig, EventError, HeadingController, PlanStatus, SonarFrameAssembler

from . import geometry as g

MS = 1_000_000


def scripted_events(seed: int = 3, n_frames: int = 60):
    """A 10 Hz sonar / 20 Hz compass event list from poses in a straight tunnel."""
    rng = random.Random(seed)
    events = [("target", 0, 0.0)]
    for k in range(n_frames):
        t = k * 100 * MS
        pose = g.Pose(0.0, -1.0 + 0.01 * k, (350 + 0.2 * k) % 360, 3.25, 0.4)
        for j, (probe, rng_m) in enumerate(zip(PROBES, g.ranges(pose))):
            events.append(("range", t + (j * 20 + 5) * MS, probe, rng_m + rng.gauss(0, 0.01)))
        for j in (0, 50):
            events.append(("heading", t + j * MS, pose.heading_deg + rng.gauss(0, 0.3)))
    events.sort(key=lambda e: e[1])
    return events


def run(events, config=None):
    ctl = HeadingController(config or ControllerConfig())
    out = []
    for e in events:
        if e[0] == "target":
            ctl.on_target(e[1], e[2])
        elif e[0] == "range":
            out.append(ctl.on_range(e[1], e[2], e[3], 0.2, 10.0))
        else:
            out.append(ctl.on_heading(e[1], e[2]))
    return out


def test_same_events_give_bit_identical_outputs() -> None:
    events = scripted_events()
    a, b = run(events), run(events)
    assert repr(a) == repr(b)  # repr shows every float to the last bit
    assert sum(o is not None for o in a) > 100


def test_plan_only_when_all_four_probes_are_fresh() -> None:
    ctl = HeadingController()
    ctl.on_heading(0, 10.0)
    pose = g.Pose(10.0, 0.5, 10.0, 3.25, 0.4)
    r = g.ranges(pose)
    assert ctl.on_range(1 * MS, "bow_right", r[0], 0.2, 10) is None
    assert ctl.on_range(2 * MS, "stern_right", r[1], 0.2, 10) is None
    assert ctl.on_range(3 * MS, "bow_right", r[0], 0.2, 10) is None  # a repeat does not complete it
    assert ctl.on_range(4 * MS, "bow_left", r[2], 0.2, 10) is None
    plan = ctl.on_range(5 * MS, "stern_left", r[3], 0.2, 10)
    assert plan is not None and plan.status == PlanStatus.OK
    assert plan.stamp_ns == 5 * MS  # the newest reading
    assert plan.range_stamps_ns == (3 * MS, 2 * MS, 4 * MS, 5 * MS)
    assert plan.heading_stamp_ns == 0
    # The next frame needs four new readings again.
    for k, probe in enumerate(PROBES[:3]):
        assert ctl.on_range((10 + k) * MS, probe, r[k], 0.2, 10) is None
    assert ctl.on_range(13 * MS, "stern_left", r[3], 0.2, 10) is not None


def test_before_first_plan_pid_aims_at_target() -> None:
    ctl = HeadingController()
    ctl.on_target(0, 325.0)
    control, cmd = ctl.on_heading(1 * MS, 310.0)
    assert control.desired_heading_deg == 325.0
    assert control.error_deg == 15.0
    assert control.plan_stamp_ns == 0
    assert control.stamp_ns == cmd.stamp_ns == 1 * MS


def test_outputs_link_to_their_inputs() -> None:
    ctl = HeadingController()
    ctl.on_heading(7 * MS, 0.0)
    r = g.ranges(g.Pose(0.0, 1.0, 0.0, 3.25, 0.4))
    plan = None
    for k, probe in enumerate(PROBES):
        plan = ctl.on_range((10 + k) * MS, probe, r[k], 0.2, 10)
    assert plan.heading_stamp_ns == 7 * MS
    control, cmd = ctl.on_heading(20 * MS, 0.5)
    assert control.plan_stamp_ns == plan.stamp_ns == 13 * MS
    assert control.desired_heading_deg == plan.desired_heading_deg
    total = control.p_term + control.i_term + control.d_term
    limit = ControllerConfig().allocator.max_yaw_moment_nm  # the PID never asks for more
    assert control.yaw_moment_nm == pytest.approx(max(-limit, min(limit, total)))
    assert control.surge_force_n == ControllerConfig().cruise_surge_n


def test_without_target_holds_first_heading() -> None:
    control, _ = HeadingController().on_heading(0, 123.0)
    assert control.desired_heading_deg == 123.0 and control.error_deg == 0.0


def test_dead_probe_does_not_stop_planning() -> None:
    ctl = HeadingController()
    r = g.ranges(g.Pose(0.0, 0.5, 0.0, 3.25, 0.4))
    plans = []
    for k in range(20):  # bow_right never reports
        t = k * 100 * MS
        ctl.on_heading(t, 0.0)
        for j, probe in enumerate(PROBES[1:], start=1):
            plans.append(ctl.on_range(t + j * MS, probe, r[j], 0.2, 10))
    made = [p for p in plans if p is not None]
    assert made and all(p.status == PlanStatus.ONE_SIDE for p in made)
    # No frame before the dead probe has been silent for max_age_s (0.5 s).
    assert made[0].stamp_ns > 500 * MS


def test_silent_compass_gives_no_heading_plans() -> None:
    ctl = HeadingController()
    ctl.on_heading(0, 0.0)
    r = g.ranges(g.Pose(0.0, 0.5, 0.0, 3.25, 0.4))
    for k, probe in enumerate(PROBES):
        plan = ctl.on_range(2_000 * MS + k, probe, r[k], 0.2, 10)
    assert plan.status == PlanStatus.NO_HEADING


def test_out_of_window_reading_is_no_wall() -> None:
    asm = SonarFrameAssembler(0.5)
    for k, probe in enumerate(PROBES):
        frame = asm.add(k, probe, 12.0 if probe == "bow_left" else 3.0, 0.2, 10.0)
    assert math.isnan(frame.bow_left) and frame.bow_right == 3.0


def test_bad_inputs() -> None:
    ctl = HeadingController()
    assert ctl.on_heading(0, math.nan) is None
    with pytest.raises(EventError, match="bow_centre"):
        ctl.on_range(0, "bow_centre", 1.0, 0.2, 10.0)
    ctl.on_target(0, math.inf)  # ignored
    assert ctl.target_heading_deg is None


def _silence_edge(stern_left_first: bool) -> HeadingController:
    """Three probes silent for 2 s, then back: the node takes the edge's readings in either order."""
    ctl = HeadingController(ControllerConfig())
    ctl.on_target(5, 10.0)
    ctl.on_heading(10, 10.0)
    for probe, t in zip(PROBES, (12, 37, 62, 87)):
        ctl.on_range(t * 1_000_000, probe, 2.0, 0.2, 10.0)
    for k in range(1, 21):  # only stern_left through the silence
        ctl.on_range((87 + 100 * k) * 1_000_000, "stern_left", 2.0, 0.2, 10.0)
    ctl.on_heading(2_100_000_000, 10.0)
    edge = [("bow_right", 2112), ("stern_right", 2137), ("bow_left", 2162), ("stern_left", 2187)]
    if stern_left_first:
        edge[2], edge[3] = edge[3], edge[2]
    for probe, t in edge:
        ctl.on_range(t * 1_000_000, probe, 2.0, 0.2, 10.0)
    return ctl


def test_plans_record_the_order_the_readings_came_in() -> None:
    in_order = _silence_edge(stern_left_first=False).plan
    swapped = _silence_edge(stern_left_first=True).plan
    assert in_order is not None and swapped is not None
    # bow_left's last reading is older than max_age_s: it does not hold the frame back.
    assert (in_order.status, in_order.range_order) == (PlanStatus.OK, "0123")
    assert (swapped.status, swapped.range_order) == (PlanStatus.ONE_SIDE, "013")
    assert swapped.range_stamps_ns[2] == 62_000_000  # the frame was completed without it
    assert in_order.target_stamp_ns == swapped.target_stamp_ns == 5


def test_control_records_the_target_it_had() -> None:
    ctl = HeadingController(ControllerConfig())
    out = ctl.on_heading(10, 350.0)
    assert out is not None and out[0].target_stamp_ns == 0  # none yet: it holds the heading
    ctl.on_target(20, 5.0)
    ctl.on_target(30, math.nan)  # ignored, and so is its stamp
    out = ctl.on_heading(40, 350.0)
    assert out is not None and out[0].target_stamp_ns == 20 and out[0].desired_heading_deg == 5.0
    ctl.reset()
    out = ctl.on_heading(50, 350.0)
    assert out is not None and out[0].target_stamp_ns == 0
