"""The planner against independent geometry (tests/onboard/geometry.py)."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from uuvlab.onboard import PlannerConfig, PlanStatus, SonarFrame, plan_heading

from . import geometry as g

WIDE = dict(min_range_m=0.0, max_range_m=1000.0)


def frame_of(pose: g.Pose, stamp_ns: int = 1_000) -> SonarFrame:
    l1, l2, l3, l4 = g.ranges(pose)
    return SonarFrame(l1, l2, l3, l4, stamp_ns)


def _pose(axis: float, frac: float, dev: float, R: float, d: float, o: float) -> g.Pose:
    # Keep the whole hull at least 0.3 m inside the walls.
    stern = frac * (R - 0.3 - o - d * abs(math.sin(math.radians(dev))))
    return g.Pose(axis, stern, (axis + dev) % 360.0, R, d, o)


poses = st.builds(
    _pose,
    axis=st.floats(0.0, 359.999),
    frac=st.floats(-1.0, 1.0),
    dev=st.floats(-40.0, 40.0),
    R=st.floats(1.5, 6.0),
    d=st.floats(0.2, 1.0),
    o=st.floats(0.0, 0.3),
)
PROPERTY = settings(max_examples=3000, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@PROPERTY
@given(pose=poses, p=st.floats(3.0, 20.0), source=st.sampled_from(["both", "right", "left"]))
def test_geometric_rule_is_exact_line_of_sight(pose: g.Pose, p: float, source: str) -> None:
    cfg = PlannerConfig(
        probe_separation_m=pose.separation_m,
        tunnel_half_width_m=pose.half_width_m,
        planning_distance_m=p,
        offset_source=source,
        probe_lateral_offset_m=pose.probe_offset_m,
        **WIDE,
    )
    plan = plan_heading(frame_of(pose), pose.heading_deg, pose.axis_deg, cfg)
    alpha1, alpha3, lateral = g.line_of_sight(pose, p)
    assert plan.status == PlanStatus.OK
    assert plan.alpha1_deg == pytest.approx(alpha1, abs=1e-9)
    assert plan.alpha3_deg == pytest.approx(alpha3, abs=1e-9)
    assert plan.lateral_offset_m == pytest.approx(lateral, abs=1e-9)
    assert plan.alpha2_deg == pytest.approx(abs(alpha3 - alpha1), abs=1e-9)
    expected_desired = (pose.heading_deg + alpha3) % 360.0
    assert math.cos(math.radians(plan.desired_heading_deg - expected_desired)) == pytest.approx(1.0, abs=1e-15)


@pytest.mark.slow
@PROPERTY
@given(pose=poses, p=st.floats(3.0, 20.0))
def test_paper_rule_matches_literal_equations(pose: g.Pose, p: float) -> None:
    pose = g.Pose(pose.axis_deg, pose.stern_offset_m, pose.heading_deg, pose.half_width_m, pose.separation_m)
    cfg = PlannerConfig(
        probe_separation_m=pose.separation_m,
        tunnel_half_width_m=pose.half_width_m,
        planning_distance_m=p,
        rule="paper",
        offset_source="right",
        **WIDE,
    )
    l1, l2, l3, l4 = g.ranges(pose)
    a1 = math.atan((l1 - l2) / pose.separation_m)
    a2 = abs(math.radians(g.line_of_sight(pose, p)[1] - g.line_of_sight(pose, p)[0]))
    # Stay clear of the branch boundaries, where one rounding flips the branch.
    assume(abs(a2 - 2 * abs(a1)) > 1e-9 and abs(a2 - abs(a1)) > 1e-9)
    plan = plan_heading(SonarFrame(l1, l2, l3, l4, 0), pose.heading_deg, pose.axis_deg, cfg)
    expected = g.paper_literal(l1, l2, l3, l4, pose.half_width_m, pose.separation_m, p)
    # The literal Eq. 19 is an arccos, good only to about 1e-16/angle rad near 0:
    # that is the transcription's own error, not the planner's.
    tol_deg = 1e-9 + math.degrees(1e-15 / max(a2, 1e-300))
    assert plan.alpha3_deg == pytest.approx(expected, abs=tol_deg)


@pytest.mark.slow
@PROPERTY
@given(pose=poses, p=st.floats(3.0, 20.0))
def test_paper_rule_wrong_only_where_heading_leans_in_by_less_than_half(pose: g.Pose, p: float) -> None:
    base = dict(
        probe_separation_m=pose.separation_m,
        tunnel_half_width_m=pose.half_width_m,
        planning_distance_m=p,
        probe_lateral_offset_m=pose.probe_offset_m,
        **WIDE,
    )
    frame = frame_of(pose)
    paper = plan_heading(frame, pose.heading_deg, pose.axis_deg, PlannerConfig(rule="paper", **base))
    alpha1, alpha3, _ = g.line_of_sight(pose, p)
    los = alpha3 - alpha1  # signed line-of-sight angle from the axis
    assume(abs(abs(los) - 2 * abs(alpha1)) > 1e-6 and abs(abs(los) - abs(alpha1)) > 1e-6)
    leans_in_by_less_than_half = alpha1 * los < 0 and abs(los) > 2 * abs(alpha1)
    if leans_in_by_less_than_half:
        assert paper.alpha3_deg == pytest.approx(math.copysign(abs(alpha1) + abs(los), alpha3), abs=1e-9)
    else:
        assert paper.alpha3_deg == pytest.approx(alpha3, abs=1e-9)
    # The direction is always right (where there is a direction to speak of).
    if abs(alpha3) > 1e-6:
        assert paper.alpha3_deg * alpha3 > 0


def test_design_pose_paper_asks_13_7_geometry_9_7() -> None:
    # DESIGN 3.1: stern 2 m left of the axis, bow 2 deg right, d = 0.4 m, p = 10 m.
    pose = g.Pose(axis_deg=0.0, stern_offset_m=-2.0, heading_deg=2.0, half_width_m=3.25, separation_m=0.4)
    frame = frame_of(pose)
    paper = plan_heading(frame, 2.0, 0.0, PlannerConfig(rule="paper"))
    geometric = plan_heading(frame, 2.0, 0.0, PlannerConfig(rule="geometric"))
    assert round(paper.alpha3_deg, 1) == 13.7
    assert round(geometric.alpha3_deg, 1) == 9.7
    assert geometric.alpha3_deg == pytest.approx(g.line_of_sight(pose, 10.0)[1], abs=1e-9)


def test_both_sides_offset_does_not_depend_on_R() -> None:
    pose = g.Pose(axis_deg=30.0, stern_offset_m=0.8, heading_deg=22.0, half_width_m=3.25, separation_m=0.4)
    frame = frame_of(pose)
    results = {
        plan_heading(frame, 22.0, 30.0, PlannerConfig(tunnel_half_width_m=R)).alpha3_deg
        for R in (0.5, 2.0, 3.25, 7.0, 50.0)
    }
    assert len(results) == 1
    # ...whereas a one-sided offset does depend on it.
    one_sided = {
        plan_heading(frame, 22.0, 30.0, PlannerConfig(tunnel_half_width_m=R, offset_source="right")).alpha3_deg
        for R in (2.0, 3.25)
    }
    assert len(one_sided) == 2


@pytest.mark.parametrize("dead", [0, 1, 2, 3])
def test_one_dead_probe_falls_back_to_the_other_side(dead: int) -> None:
    pose = g.Pose(axis_deg=0.0, stern_offset_m=-1.0, heading_deg=350.0, half_width_m=3.25, separation_m=0.4)
    ranges = list(g.ranges(pose))
    ranges[dead] = math.nan
    plan = plan_heading(SonarFrame(*ranges, stamp_ns=0), 350.0, 0.0, PlannerConfig())
    alpha1, alpha3, lateral = g.line_of_sight(pose, 10.0)
    assert plan.status == PlanStatus.ONE_SIDE
    assert plan.alpha3_deg == pytest.approx(alpha3, abs=1e-9)
    assert plan.lateral_offset_m == pytest.approx(lateral, abs=1e-9)


def test_no_walls_holds_last_desired_heading() -> None:
    pose = g.Pose(axis_deg=0.0, stern_offset_m=1.0, heading_deg=5.0, half_width_m=3.25, separation_m=0.4)
    cfg = PlannerConfig()
    first = plan_heading(frame_of(pose), 5.0, 0.0, cfg)
    blind = SonarFrame(None, math.nan, 99.0, 0.01, 2_000)  # missing, NaN, beyond max, below min
    plan = plan_heading(blind, 7.0, 0.0, cfg, previous=first)
    assert plan.status == PlanStatus.NO_WALLS
    assert plan.desired_heading_deg == first.desired_heading_deg
    assert not any(math.isnan(v) for v in (plan.alpha1_deg, plan.alpha2_deg, plan.alpha3_deg, plan.lateral_offset_m))
    # With no previous plan the target is held.
    assert plan_heading(blind, 7.0, 12.0, cfg).desired_heading_deg == 12.0


def test_old_reading_is_invalid() -> None:
    pose = g.Pose(axis_deg=0.0, stern_offset_m=0.0, heading_deg=3.0, half_width_m=3.25, separation_m=0.4)
    l1, l2, l3, l4 = g.ranges(pose)
    stamps = (0, 2_000_000_000, 2_000_000_000, 2_000_000_000)  # bow_right is 2 s old
    plan = plan_heading(SonarFrame(l1, l2, l3, l4, 2_000_000_000, stamps), 3.0, 0.0, PlannerConfig(max_age_s=0.5))
    assert plan.status == PlanStatus.ONE_SIDE
    assert plan.range_stamps_ns == stamps


def test_no_heading_status_holds_desired() -> None:
    pose = g.Pose(axis_deg=0.0, stern_offset_m=0.5, heading_deg=0.0, half_width_m=3.25, separation_m=0.4)
    plan = plan_heading(frame_of(pose), None, 0.0, PlannerConfig())
    assert plan.status == PlanStatus.NO_HEADING
    assert plan.desired_heading_deg == 0.0


def test_alpha3_sign_convention_turns_toward_the_axis() -> None:
    # Bow 1 m left of the axis, parallel to it: turn right (alpha3 > 0), desired > heading.
    pose = g.Pose(axis_deg=90.0, stern_offset_m=-1.0, heading_deg=90.0, half_width_m=3.25, separation_m=0.4)
    plan = plan_heading(frame_of(pose), 90.0, 90.0, PlannerConfig())
    assert plan.alpha3_deg > 0 and plan.desired_heading_deg > 90.0
    assert plan.lateral_offset_m == pytest.approx(-1.0, abs=1e-12)
