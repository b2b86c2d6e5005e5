"""Ray casting and station/offset against hand-worked geometry."""

from __future__ import annotations

import math

import pytest

from uuvlab.sim.tunnel import Tunnel


def test_straight_north_tunnel() -> None:
    t = Tunnel.straight(160.0, 3.25, 0.0)
    loc = t.locate((1.0, 10.0))
    assert loc.station_m == pytest.approx(10.0) and loc.lateral_offset_m == pytest.approx(1.0)
    assert loc.axis_heading_deg == pytest.approx(0.0)
    assert t.ray_distance((1.0, 10.0), 90.0) == pytest.approx(2.25)  # to the east (right) wall
    assert t.ray_distance((1.0, 10.0), 270.0) == pytest.approx(4.25)  # to the west (left) wall
    assert t.ray_distance((1.0, 10.0), 45.0) == pytest.approx(2.25 / math.sin(math.radians(45)))
    assert math.isinf(t.ray_distance((1.0, 10.0), 0.0))  # along the axis: out through the open end


def test_rotated_tunnel_hand_worked_pose() -> None:
    # Axis 30 deg: u = (0.5, 0.8660), right normal n = (0.8660, -0.5).
    t = Tunnel.straight(100.0, 3.25, 30.0)
    point = (12 * 0.5 - 0.5 * 0.8660254037844386, 12 * 0.8660254037844386 + 0.5 * 0.5)  # station 12, 0.5 m left
    loc = t.locate(point)
    assert loc.station_m == pytest.approx(12.0) and loc.lateral_offset_m == pytest.approx(-0.5)
    assert t.ray_distance(point, 120.0) == pytest.approx(3.75)  # perpendicular, to the right wall
    assert t.ray_distance(point, 300.0) == pytest.approx(2.75)  # perpendicular, to the left wall
    assert t.ray_distance(point, 75.0) == pytest.approx(3.75 / math.cos(math.radians(45)))
    assert t.point_at(12.0, -0.5) == pytest.approx(point)


def test_right_angle_bend_keeps_its_width() -> None:
    # North 10 m, then east 10 m: the right wall turns at (3.25, 6.75), the left at (-3.25, 13.25).
    t = Tunnel.with_bends(((10.0, 0.0), (10.0, 90.0)), 3.25)
    assert t.length_m == pytest.approx(20.0)
    assert t.ray_distance((0.0, 5.0), 90.0) == pytest.approx(3.25)
    assert t.ray_distance((0.0, 5.0), 0.0) == pytest.approx(8.25)  # up to the left wall of the second leg
    assert t.ray_distance((5.0, 10.0), 180.0) == pytest.approx(3.25)  # second leg, south = its right wall
    loc = t.locate((15.0, 9.0))
    assert loc.station_m == pytest.approx(25.0) and loc.lateral_offset_m == pytest.approx(1.0)
    assert loc.axis_heading_deg == pytest.approx(90.0)
    assert t.axis_heading_deg(5.0) == pytest.approx(0.0) and t.axis_heading_deg(15.0) == pytest.approx(90.0)


def test_bad_tunnels_are_refused() -> None:
    with pytest.raises(ValueError):
        Tunnel(((0.0, 0.0),), 3.0)
    with pytest.raises(ValueError):
        Tunnel.straight(10.0, 0.0)
