"""Probe and compass models against hand-worked geometry and published sound speeds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uuvlab.sim.sensors import CompassModel, SonarModel, sound_speed_mps
from uuvlab.sim.tunnel import Tunnel
from uuvlab.sim.vehicle import VehicleState

TUNNEL = Tunnel.straight(160.0, 3.25, 0.0)


def rng() -> np.random.Generator:
    return np.random.default_rng(0)


def test_sound_speed_matches_published_fresh_water_values() -> None:
    # Bilaniuk & Wong (1993), pure water at atmospheric pressure: 1402.4 m/s at 0 degC, 1482.3 at 20 degC.
    assert sound_speed_mps(0.0, 0.0, 0.0) == pytest.approx(1402.4, abs=1.0)
    assert sound_speed_mps(20.0, 0.0, 0.0) == pytest.approx(1482.3, abs=1.5)


def test_probes_see_the_walls_perpendicular_to_the_hull() -> None:
    sonar = SonarModel(separation_m=0.4, lateral_offset_m=0.17)
    # Centre 1 m right of the axis, heading 10 deg right of it.
    a = math.radians(10.0)
    s = VehicleState(1.0, 20.0, 10.0)
    bow_x = 1.0 + 0.2 * math.sin(a)
    stern_x = 1.0 - 0.2 * math.sin(a)
    # Each probe face is 0.17 m out along the beam; the beam crosses the wall at 1/cos(a).
    expect = {
        "bow_right": (3.25 - bow_x) / math.cos(a) - 0.17,
        "stern_right": (3.25 - stern_x) / math.cos(a) - 0.17,
        "bow_left": (3.25 + bow_x) / math.cos(a) - 0.17,
        "stern_left": (3.25 + stern_x) / math.cos(a) - 0.17,
    }
    for probe, value in expect.items():
        assert sonar.true_range_m(TUNNEL, s, probe) == pytest.approx(value, abs=1e-9), probe
        assert sonar.measure(sonar.true_range_m(TUNNEL, s, probe), rng()) == pytest.approx(value, abs=1e-9)


def test_uncompensated_temperature_scales_every_range() -> None:
    sonar = SonarModel(water_temperature_c=8.0, compensation_temperature_c=25.0)
    c_water, c_assumed = sound_speed_mps(8.0), sound_speed_mps(25.0)
    tof = 2 * 3.0 / c_water  # Eq. 13: the echo returns after 2 L / c
    assert sonar.measure(3.0, rng()) == pytest.approx(0.5 * c_assumed * tof)
    assert sonar.range_scale > 1.02  # warmer assumed water: faster sound, longer ranges
    assert SonarModel(water_temperature_c=8.0).measure(3.0, rng()) == 3.0


def test_out_of_window_readings_are_reported_as_rep117_infinities() -> None:
    sonar = SonarModel(min_range_m=0.3, max_range_m=2.0)
    assert sonar.measure(2.5, rng()) == math.inf
    assert sonar.measure(0.1, rng()) == -math.inf
    assert sonar.measure(math.inf, rng()) == math.inf


def test_noise_is_seeded_and_has_the_asked_spread() -> None:
    sonar = SonarModel(noise_std_m=0.02)
    a = [sonar.measure(3.0, np.random.default_rng(7)) for _ in range(3)]
    assert a[0] == a[1] == a[2]
    g = np.random.default_rng(1)
    samples = np.array([sonar.measure(3.0, g) for _ in range(4000)])
    assert samples.mean() == pytest.approx(3.0, abs=0.002) and samples.std() == pytest.approx(0.02, rel=0.06)


def test_dead_probe_burst_and_dropouts() -> None:
    g = rng()
    dead = SonarModel(dead_probe="stern_left")
    assert not any(dead.publishes("stern_left", t, g) for t in range(100))
    assert all(dead.publishes("bow_left", t, g) for t in range(100))
    burst = SonarModel(burst_start_s=20.0, burst_end_s=26.0, burst_probes=("bow_right",))
    assert not burst.publishes("bow_right", 20.0, g) and burst.publishes("bow_right", 26.0, g)
    assert burst.publishes("bow_left", 22.0, g)
    lossy = SonarModel(dropout_probability=0.2)
    share = np.mean([not lossy.publishes("bow_left", 1.0, g) for _ in range(5000)])
    assert share == pytest.approx(0.2, abs=0.02)
    with pytest.raises(ValueError):
        SonarModel(dead_probe="bow")


def test_compass_bias_noise_and_wrap() -> None:
    assert CompassModel(bias_deg=0.5).measure(359.8, rng()) == pytest.approx(0.3)
    assert CompassModel(bias_deg=-1.0).measure(0.4, rng()) == pytest.approx(359.4)
    g = np.random.default_rng(3)
    readings = np.array([CompassModel(noise_std_deg=0.5).measure(180.0, g) for _ in range(4000)])
    assert readings.std() == pytest.approx(0.5, rel=0.06)
    assert all(0.0 <= CompassModel(noise_std_deg=2.0).measure(0.0, g) < 360.0 for _ in range(500))
