"""The tunnel: a centreline polyline in (east, north) metres and a half-width.

The walls are the centreline offset by the half-width to either side, with
mitred corners, so a bend keeps its width. ``locate`` gives the station
(distance along the centreline) and the signed lateral offset (+ right of the
direction of travel) of a point; ``ray_distance`` casts a ray to the nearest
wall. The tunnel's ends are open: a ray that leaves through an end sees nothing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from uuvlab.onboard import wrap360

Point = tuple[float, float]


def heading_unit(heading_deg: float) -> Point:
    """Compass heading -> (east, north) unit vector."""
    a = math.radians(heading_deg)
    return (math.sin(a), math.cos(a))


def direction_deg(d: Point) -> float:
    """(east, north) direction -> compass heading in [0, 360)."""
    return wrap360(math.degrees(math.atan2(d[0], d[1])))


@dataclass(frozen=True)
class Location:
    """Where a point is relative to the centreline."""

    station_m: float
    lateral_offset_m: float
    axis_heading_deg: float


@dataclass(frozen=True)
class Tunnel:
    """Centreline vertices (east, north) in metres and the half-width R."""

    centreline: tuple[Point, ...]
    half_width_m: float
    # Derived once from the two fields above (rays are cast against it at every probe reading).
    _walls: tuple[tuple[Point, Point], ...] = field(init=False, repr=False, compare=False)
    # Likewise (``locate`` runs at every compass reading and, with a current in a bent tunnel, every step).
    _segs: tuple[tuple[Point, Point, float, float], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if len(self.centreline) < 2:
            raise ValueError("a tunnel centreline needs at least two points")
        if not self.half_width_m > 0:
            raise ValueError(f"tunnel half-width must be > 0, got {self.half_width_m!r}")
        object.__setattr__(self, "_segs", self._build_segments())
        object.__setattr__(self, "_walls", self._build_walls())

    @classmethod
    def straight(
        cls, length_m: float, half_width_m: float, axis_heading_deg: float = 0.0, origin: Point = (0.0, 0.0)
    ) -> Tunnel:
        """A straight tunnel from ``origin`` along ``axis_heading_deg``."""
        ux, uy = heading_unit(axis_heading_deg)
        return cls((origin, (origin[0] + length_m * ux, origin[1] + length_m * uy)), half_width_m)

    @classmethod
    def with_bends(cls, legs: Sequence[tuple[float, float]], half_width_m: float, origin: Point = (0.0, 0.0)) -> Tunnel:
        """A polyline of legs ``(length_m, heading_deg)``, each starting where the last ended."""
        pts = [origin]
        for length_m, heading_deg in legs:
            ux, uy = heading_unit(heading_deg)
            x, y = pts[-1]
            pts.append((x + length_m * ux, y + length_m * uy))
        return cls(tuple(pts), half_width_m)

    # --- geometry -----------------------------------------------------------------

    def _segments(self) -> tuple[tuple[Point, Point, float, float], ...]:
        """(start, unit direction, length, station at start) per centreline segment."""
        return self._segs

    @property
    def segments(self) -> tuple[tuple[Point, Point, float, float], ...]:
        """(start, unit direction, length, station at start) per centreline segment."""
        return self._segs

    @property
    def walls(self) -> tuple[tuple[Point, Point], ...]:
        """The wall segments, right wall then left, mitred at the bends (what rays are cast against)."""
        return self._walls

    def _build_segments(self) -> tuple[tuple[Point, Point, float, float], ...]:
        out = []
        station = 0.0
        for (x0, y0), (x1, y1) in zip(self.centreline, self.centreline[1:]):
            length = math.hypot(x1 - x0, y1 - y0)
            out.append(((x0, y0), ((x1 - x0) / length, (y1 - y0) / length), length, station))
            station += length
        return tuple(out)

    def _build_walls(self) -> tuple[tuple[Point, Point], ...]:
        """Wall segments: the centreline offset by +-R with mitred joints."""
        segs = self._segments()
        walls: list[tuple[Point, Point]] = []
        for side in (1.0, -1.0):  # +1 right wall, -1 left wall
            pts = []
            for i, p in enumerate(self.centreline):
                # Right-hand normal of a direction (e, n) is (n, -e).
                normals = []
                if i > 0:
                    d = segs[i - 1][1]
                    normals.append((d[1], -d[0]))
                if i < len(segs):
                    d = segs[i][1]
                    normals.append((d[1], -d[0]))
                nx = sum(n[0] for n in normals)
                ny = sum(n[1] for n in normals)
                norm = math.hypot(nx, ny)
                nx, ny = nx / norm, ny / norm
                # Mitre: the offset point lies R from both adjacent segments.
                cos_half = nx * normals[0][0] + ny * normals[0][1]
                k = side * self.half_width_m / cos_half
                pts.append((p[0] + k * nx, p[1] + k * ny))
            walls.extend(zip(pts, pts[1:]))
        return tuple(walls)

    @property
    def length_m(self) -> float:
        """Length of the centreline."""
        return sum(s[2] for s in self._segments())

    def point_at(self, station_m: float, lateral_offset_m: float = 0.0) -> Point:
        """World point at a station along the centreline, offset to the right."""
        segs = self._segments()
        for start, d, length, s0 in segs:
            if station_m <= s0 + length or (start, d, length, s0) == segs[-1]:
                a = station_m - s0
                return (start[0] + a * d[0] + lateral_offset_m * d[1], start[1] + a * d[1] - lateral_offset_m * d[0])
        raise AssertionError("unreachable")

    def axis_heading_deg(self, station_m: float) -> float:
        """Compass direction of the centreline at a station."""
        segs = self._segments()
        d = segs[-1][1]
        for _start, d_seg, length, s0 in segs:
            if station_m <= s0 + length:
                d = d_seg
                break
        return direction_deg(d)

    def locate(self, point: Point) -> Location:
        """Station and signed lateral offset (+ right) of a point, on the nearest segment."""
        best: tuple[float, float, float, Point] | None = None
        segs = self._segments()
        for i, (start, d, length, s0) in enumerate(segs):
            rx, ry = point[0] - start[0], point[1] - start[1]
            along = rx * d[0] + ry * d[1]
            lo = -math.inf if i == 0 else 0.0
            hi = math.inf if i == len(segs) - 1 else length
            a = min(max(along, lo), hi)
            px, py = start[0] + a * d[0], start[1] + a * d[1]
            dist = math.hypot(point[0] - px, point[1] - py)
            if best is None or dist < best[0]:
                lateral = rx * d[1] - ry * d[0]
                best = (dist, s0 + a, lateral, d)
        assert best is not None
        _dist, station, lateral, d = best
        return Location(station, lateral, direction_deg(d))

    def ray_distance(self, origin: Point, heading_deg: float) -> float:
        """Distance from ``origin`` along compass direction ``heading_deg`` to the first wall (inf if none)."""
        ux, uy = heading_unit(heading_deg)
        best = math.inf
        for (ax, ay), (bx, by) in self._walls:
            ex, ey = bx - ax, by - ay
            denom = ux * ey - uy * ex
            if denom == 0.0:
                continue  # parallel to this wall segment
            wx, wy = ax - origin[0], ay - origin[1]
            t = (wx * ey - wy * ex) / denom
            s = (wx * uy - wy * ux) / denom
            if t > 0.0 and -1e-12 <= s <= 1.0 + 1e-12 and t < best:
                best = t
        return best
