"""Sensor models: the four ranging probes and the compass.

Each probe is a point on the hull (bow or stern, +-d/2 along the hull from
the vehicle's centre, on the hull's side) looking perpendicular to the hull.
It measures a time of flight ``t = 2 L / c_water`` to the wall and reports
``L = c_assumed t / 2`` (the paper's Eq. 13): when the probe's temperature
compensation uses the wrong temperature, ``c_assumed != c_water`` and every
range is scaled by ``c_assumed / c_water``.

Out-of-window returns are reported as sensor_msgs/Range asks (REP 117):
``+inf`` when nothing is seen within ``max_range_m`` and ``-inf`` when the
wall is closer than ``min_range_m``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uuvlab.onboard import PROBES, wrap360

from .tunnel import Point, Tunnel, heading_unit
from .vehicle import VehicleState

#: (+1 bow / -1 stern, +1 right / -1 left) for each probe name.
PROBE_PLACES = {"bow_right": (1, 1), "stern_right": (-1, 1), "bow_left": (1, -1), "stern_left": (-1, -1)}


def sound_speed_mps(temperature_c: float, salinity_psu: float = 0.0, depth_m: float = 1.0) -> float:
    """Speed of sound in water (Medwin's formula, 0-35 degC, 0-45 PSU, < 1000 m)."""
    t = temperature_c
    return (
        1449.2 + 4.6 * t - 0.055 * t * t + 0.00029 * t**3 + (1.34 - 0.010 * t) * (salinity_psu - 35.0) + 0.016 * depth_m
    )


@dataclass(frozen=True)
class SonarModel:
    """The four ultrasonic probes (paper section 2.2; DESIGN 5).

    ``compensation_temperature_c`` of None means the probe compensates with
    the true water temperature (no bias). ``dropout_probability`` drops single
    readings (no message); ``dead_probe`` never publishes; between
    ``burst_start_s`` and ``burst_end_s`` the probes of ``burst_probes``
    (all four when empty) publish nothing.
    """

    separation_m: float = 0.40
    lateral_offset_m: float = 0.0
    min_range_m: float = 0.2
    max_range_m: float = 10.0
    field_of_view_rad: float = 0.1
    noise_std_m: float = 0.0
    water_temperature_c: float = 15.0
    salinity_psu: float = 0.0
    compensation_temperature_c: float | None = None
    dropout_probability: float = 0.0
    dead_probe: str | None = None
    burst_start_s: float | None = None
    burst_end_s: float | None = None
    burst_probes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for name in ((self.dead_probe,) if self.dead_probe else ()) + tuple(self.burst_probes):
            if name not in PROBES:
                raise ValueError(f"unknown probe {name!r}; expected one of {', '.join(PROBES)}")

    @property
    def range_scale(self) -> float:
        """Reported / true range: ``c_assumed / c_water`` (1 when compensated)."""
        if self.compensation_temperature_c is None:
            return 1.0
        return sound_speed_mps(self.compensation_temperature_c, self.salinity_psu) / sound_speed_mps(
            self.water_temperature_c, self.salinity_psu
        )

    def mount_point(self, state: VehicleState, probe: str) -> Point:
        """World position of a probe on the hull."""
        along, side = PROBE_PLACES[probe]
        fx, fy = heading_unit(state.heading_deg)
        rx, ry = fy, -fx  # starboard
        a = along * 0.5 * self.separation_m
        o = side * self.lateral_offset_m
        return (state.x_m + a * fx + o * rx, state.y_m + a * fy + o * ry)

    def beam_heading_deg(self, state: VehicleState, probe: str) -> float:
        """Compass direction a probe looks in: perpendicular to the hull, outward."""
        return wrap360(state.heading_deg + 90.0 * PROBE_PLACES[probe][1])

    def true_range_m(self, tunnel: Tunnel, state: VehicleState, probe: str) -> float:
        """Geometric distance from the probe to the wall along its beam."""
        return tunnel.ray_distance(self.mount_point(state, probe), self.beam_heading_deg(state, probe))

    def publishes(self, probe: str, t_s: float, rng: np.random.Generator) -> bool:
        """Whether this reading is sent at all (dead probe, dropout burst, random dropout)."""
        # Draw first, so the stream of random numbers does not depend on the other options.
        dropped = rng.random() < self.dropout_probability
        if probe == self.dead_probe:
            return False
        if self._in_burst(t_s) and (not self.burst_probes or probe in self.burst_probes):
            return False
        return not dropped

    def _in_burst(self, t_s: float) -> bool:
        start, end = self.burst_start_s, self.burst_end_s
        return start is not None and t_s >= start and (end is None or t_s < end)

    def measure(self, true_range_m: float, rng: np.random.Generator) -> float:
        """The range the probe reports for a true distance (Eq. 13, noise, window)."""
        noise = self.noise_std_m * rng.standard_normal()
        if not math.isfinite(true_range_m):
            return math.inf
        reported = true_range_m * self.range_scale + noise
        if reported > self.max_range_m:
            return math.inf
        if reported < self.min_range_m:
            return -math.inf
        return reported


@dataclass(frozen=True)
class CompassModel:
    """Electronic compass: true heading + bias + Gaussian noise, wrapped to [0, 360)."""

    noise_std_deg: float = 0.0
    bias_deg: float = 0.0

    def measure(self, true_heading_deg: float, rng: np.random.Generator) -> float:
        """One reading."""
        noise = self.noise_std_deg * rng.standard_normal()
        return wrap360(true_heading_deg + self.bias_deg + noise)
