"""Heading planner: four probe ranges and the heading in, a desired heading out.

The paper's section 3 (Eqs. 16-21) with the ambiguities resolved as in
DESIGN 3.1. Frame: x to the right of the tunnel axis, y along it; the origin
is on the axis level with the stern (the paper's A1), the bow is A2 and the
aim point A3 = (0, p). alpha1 > 0 means the bow points left of the axis;
alpha3 > 0 means "turn right" (heading increases).
"""

from __future__ import annotations

import math
from typing import Optional, Tuple

from .angles import wrap360
from .config import PlannerConfig
from .messages import HeadingPlan, PlanStatus, SonarFrame

_DEG = 180.0 / math.pi


def _sides(
    ranges: Tuple[float, ...], stamps: Tuple[int, ...], frame_ns: int, config: PlannerConfig
) -> Tuple[bool, bool]:
    """Whether each side has two usable readings: inside [min, max] range, not NaN,
    and not older than max_age_s (assumption 5). Unrolled: it runs 10-50 times a second."""
    lo, hi = config.min_range_m, config.max_range_m
    oldest = frame_ns - config.max_age_s * 1e9
    r0, r1, r2, r3 = ranges
    s0, s1, s2, s3 = stamps
    right = lo <= r0 <= hi and lo <= r1 <= hi and s0 >= oldest and s1 >= oldest
    left = lo <= r2 <= hi and lo <= r3 <= hi and s2 >= oldest and s3 >= oldest
    return right, left


def _pose(
    l1: float, l2: float, l3: float, l4: float, right: bool, left: bool, config: PlannerConfig
) -> Tuple[float, float, float]:
    """alpha1 (rad), bow lateral position x and bow station y (m) from the usable sides."""
    d = config.probe_separation_m
    if right and left:
        a1 = 0.5 * (math.atan((l1 - l2) / d) + math.atan((l4 - l3) / d))
    elif right:
        a1 = math.atan((l1 - l2) / d)
    else:
        a1 = math.atan((l4 - l3) / d)
    c, s = math.cos(a1), math.sin(a1)
    o = config.probe_lateral_offset_m
    R = config.tunnel_half_width_m
    source = config.offset_source
    if right and left and source == "both":
        # Both walls seen: the half-width cancels out.
        x = 0.5 * (l3 - l1) * c
    elif right and (source == "right" or not left):
        x = -((l2 + o) * c - R + d * s)  # the paper's A2.x
    else:
        x = -R + (l4 + o) * c - d * s  # the mirror image from the left wall
    return a1, x, d * c


def _alpha3_geometric(a1: float, x: float, y: float, p: float) -> Tuple[float, float]:
    """alpha2 = |line of sight| and the signed alpha3, in radians."""
    lam = math.atan2(-x, p - y)
    return abs(lam), lam + a1


def _alpha3_paper(a1: float, x: float, y: float, p: float) -> Tuple[float, float]:
    """Eq. 19 for alpha2, Eq. 20 for beta, Eq. 21 for the size, Table 3 for the sign.

    Eqs. 19 and 20 are arccos of normalised dot products; they are evaluated
    here as atan2(|cross|, dot) of the same vectors, which is the same angle
    but keeps full precision near 0 and 180 deg, where arccos loses half the
    digits.
    """
    ahead = p - y
    a2 = math.atan2(abs(x), ahead)  # angle between A2->A3 and O->A3 (Eq. 19)
    # beta: angle between A2->A1 = (d sin a1, -d cos a1) and A2->A3 = (-x, ahead) (Eq. 20)
    sa, ca = math.sin(a1), math.cos(a1)
    beta = math.atan2(abs(sa * ahead - ca * x), -sa * x - ca * ahead)
    abs_a1 = abs(a1)
    size = abs_a1 + a2 if beta <= math.pi - abs_a1 else abs(abs_a1 - a2)
    # Table 3, read consistently (DESIGN 3.1): bow left of (or on) the axis.
    if x <= 0.0:
        right = True if a1 >= 0.0 else a2 > abs_a1
    else:
        right = False if a1 <= 0.0 else not (a2 > abs_a1)
    return a2, size if right else -size


def plan_heading(
    frame: SonarFrame,
    heading_deg: Optional[float],
    target_heading_deg: Optional[float],
    config: PlannerConfig,
    previous: Optional[HeadingPlan] = None,
    heading_stamp_ns: int = 0,
    target_stamp_ns: int = 0,
    range_order: str = "",
) -> HeadingPlan:
    """Plan the desired heading for one sonar frame.

    ``heading_deg`` of None or NaN gives status ``NO_HEADING``; no usable side
    gives ``NO_WALLS``. In both the desired heading of ``previous`` is held
    (the target heading when there is none). Never returns NaN: where a value
    cannot be computed it is 0.0 and ``status`` says why. ``heading_stamp_ns``,
    ``target_stamp_ns`` and ``range_order`` are the links the plan carries (which
    inputs it was made from, DESIGN 6); they do not change the plan's values.
    """
    ranges = frame.ranges_m()
    stamps = frame.stamps_ns()
    right, left = _sides(ranges, stamps, frame.stamp_ns, config)
    # None when there is no usable compass reading (absent or NaN).
    heading = heading_deg if heading_deg is not None and math.isfinite(heading_deg) else None

    if target_heading_deg is not None and math.isfinite(target_heading_deg):
        target = wrap360(target_heading_deg)
    elif previous is not None:
        target = previous.target_heading_deg
    else:
        target = wrap360(heading) if heading is not None else 0.0
    held = previous.desired_heading_deg if previous is not None else target

    # what the plan was made from (DESIGN 6): the same on every return below
    inputs = (frame.stamp_ns, heading_stamp_ns, stamps, ranges)
    links = (target_stamp_ns, range_order)
    if not (right or left):
        return HeadingPlan(*inputs, 0.0, 0.0, 0.0, held, target, 0.0, PlanStatus.NO_WALLS, *links)

    l1, l2, l3, l4 = ranges
    a1, x, y = _pose(l1, l2, l3, l4, right, left, config)
    p = config.planning_distance_m
    if config.rule == "paper":
        a2, a3 = _alpha3_paper(a1, x, y, p)
    else:
        a2, a3 = _alpha3_geometric(a1, x, y, p)
    alpha3_deg = a3 * _DEG
    if heading is not None:
        desired = wrap360(heading + alpha3_deg)
        status = PlanStatus.OK if (right and left) else PlanStatus.ONE_SIDE
    else:
        desired, status = held, PlanStatus.NO_HEADING
    return HeadingPlan(*inputs, a1 * _DEG, a2 * _DEG, alpha3_deg, desired, target, x, status, *links)
