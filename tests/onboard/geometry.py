"""Independent geometry for the planner tests: a straight tunnel in world
coordinates (east, north), a vehicle pose, ray-cast probe ranges and the exact
line-of-sight heading to the aim point.

Written from scratch in world coordinates, not in the planner's axis frame, so
the planner is checked against geometry it does not share.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

Vec = tuple[float, float]


def unit(heading_deg: float) -> Vec:
    """Compass heading -> (east, north) unit vector."""
    a = math.radians(heading_deg)
    return (math.sin(a), math.cos(a))


def dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1]


def add(a: Vec, b: Vec, k: float = 1.0) -> Vec:
    return (a[0] + k * b[0], a[1] + k * b[1])


@dataclass(frozen=True)
class Pose:
    """Tunnel axis direction, the stern probe station's lateral offset from the
    axis (+ right), the vehicle heading, probe separation d and probe face offset."""

    axis_deg: float
    stern_offset_m: float
    heading_deg: float
    half_width_m: float
    separation_m: float
    probe_offset_m: float = 0.0
    axis_origin: Vec = (12.0, -7.0)


def _ray_to_wall(origin: Vec, direction: Vec, pose: Pose, side: float) -> float:
    """Distance from origin along direction to the wall at side*R across the axis."""
    n = unit(pose.axis_deg + 90.0)  # right of the axis
    rel = add(origin, pose.axis_origin, -1.0)
    return (side * pose.half_width_m - dot(rel, n)) / dot(direction, n)


def points(pose: Pose) -> tuple[Vec, Vec]:
    """World positions of the stern and bow probe stations on the centreline."""
    u = unit(pose.axis_deg)
    n = unit(pose.axis_deg + 90.0)
    stern = add(add(pose.axis_origin, u, 25.0), n, pose.stern_offset_m)
    bow = add(stern, unit(pose.heading_deg), pose.separation_m)
    return stern, bow


def ranges(pose: Pose) -> tuple[float, float, float, float]:
    """bow_right, stern_right, bow_left, stern_left ranges from the probe faces."""
    stern, bow = points(pose)
    right = unit(pose.heading_deg + 90.0)
    left = unit(pose.heading_deg - 90.0)
    o = pose.probe_offset_m
    out = []
    for station, direction, side in ((bow, right, 1.0), (stern, right, 1.0), (bow, left, -1.0), (stern, left, -1.0)):
        face = add(station, direction, o)
        out.append(_ray_to_wall(face, direction, pose, side))
    return out[0], out[1], out[2], out[3]


def line_of_sight(pose: Pose, planning_distance_m: float) -> tuple[float, float, float]:
    """(alpha1, exact alpha3, bow lateral offset): alpha1 + = bow left of the axis,
    alpha3 = signed turn (+ right) from the heading to the bow->A3 line, where A3
    is on the axis planning_distance_m ahead of the stern's station."""
    u = unit(pose.axis_deg)
    n = unit(pose.axis_deg + 90.0)
    stern, bow = points(pose)
    station = dot(add(stern, pose.axis_origin, -1.0), u)
    a3 = add(pose.axis_origin, u, station + planning_distance_m)
    to = add(a3, bow, -1.0)
    bearing = math.degrees(math.atan2(to[0], to[1]))
    alpha3 = _wrap(bearing - pose.heading_deg)
    alpha1 = _wrap(pose.axis_deg - pose.heading_deg)
    lateral = dot(add(bow, pose.axis_origin, -1.0), n)
    return alpha1, alpha3, lateral


def _wrap(deg: float) -> float:
    # Local on purpose: the oracle must not share code with what it checks.
    return (deg + 180.0) % 360.0 - 180.0


def paper_literal(l1: float, l2: float, l3: float, l4: float, R: float, d: float, p: float) -> float:
    """alpha3 in degrees by a literal transcription of Eqs. 16, 19-21 (right side) and
    Table 3 as read in DESIGN 3.1."""
    a1 = math.atan((l1 - l2) / d)  # Eq. 16
    ax = -(l2 * math.cos(a1) - R + d * math.sin(a1))  # A2.x
    k = l2 * math.cos(a1) - R + d * math.sin(a1)
    den = math.sqrt(k**2 + (p - d * math.cos(a1)) ** 2)
    a2 = math.acos((p - d * math.cos(a1)) / den)  # Eq. 19
    beta = math.acos((l2 * math.sin(a1) * math.cos(a1) - R * math.sin(a1) - p * math.cos(a1) + d) / den)  # Eq. 20
    if beta <= math.pi - abs(a1):  # Eq. 21
        size = abs(a1) + a2
    else:
        size = abs(abs(a1) - a2)
    if ax < 0:  # bow left of the axis
        if l1 > l2:
            right = True
        elif l1 < l2:
            right = a2 > abs(a1)
        else:
            right = l1 > l3
    else:  # mirrored
        if l1 < l2:
            right = False
        elif l1 > l2:
            right = not (a2 > abs(a1))
        else:
            right = not (l3 > l1)
    return math.degrees(size if right else -size)
