"""Configuration: defaults, JSON round trip, errors naming the key."""

from __future__ import annotations

import json

import pytest

from uuvlab.onboard import AllocatorConfig, ConfigError, ControllerConfig, PidConfig, PlannerConfig


def test_paper_defaults() -> None:
    c = ControllerConfig()
    assert (c.planner.tunnel_half_width_m, c.planner.planning_distance_m, c.planner.probe_separation_m) == (
        3.25,
        10.0,
        0.40,
    )
    assert (c.planner.rule, c.planner.offset_source) == ("geometric", "both")
    assert (c.pid.kp, c.pid.ki, c.pid.kd) == (0.530, 0.400, 0.175)
    assert (c.allocator.reduction_k, c.allocator.max_thrust_n) == (0.5, 45.0)


def test_json_round_trip() -> None:
    c = ControllerConfig(
        planner=PlannerConfig(rule="paper", offset_source="right"),
        pid=PidConfig(kp=0.6, output_limit_nm=20.0),
        allocator=AllocatorConfig(mode="exact"),
        cruise_surge_n=15.0,
        initial_target_heading_deg=325.0,
    )
    text = json.dumps(c.to_dict())
    assert ControllerConfig.from_dict(json.loads(text)) == c
    assert ControllerConfig.from_dict({}) == ControllerConfig()


def test_ints_are_accepted_for_floats() -> None:
    assert ControllerConfig.from_dict({"pid": {"kp": 1}}).pid.kp == 1.0


@pytest.mark.parametrize(
    ("data", "key"),
    [
        ({"pid": {"kq": 1.0}}, "pid.kq"),
        ({"bogus": 1}, "bogus"),
        ({"pid": {"kp": "0.5"}}, "pid.kp"),
        ({"pid": {"kp": True}}, "pid.kp"),
        ({"pid": {"kp": -0.1}}, "pid.kp"),
        ({"planner": {"min_range_m": -1.0}}, "planner.min_range_m"),
        ({"planner": {"max_range_m": -3.0}}, "planner.max_range_m"),
        ({"planner": {"probe_separation_m": 0.0}}, "planner.probe_separation_m"),
        ({"planner": {"probe_separation_m": -0.4}}, "planner.probe_separation_m"),
        ({"planner": {"rule": "magic"}}, "planner.rule"),
        ({"planner": {"min_range_m": 5.0, "max_range_m": 4.0}}, "planner.max_range_m"),
        ({"allocator": {"reduction_k": 1.0}}, "allocator.reduction_k"),
        ({"allocator": {"reduction_k": 0.0}}, "allocator.reduction_k"),
        ({"allocator": {"reduction_k": 1.5}}, "allocator.reduction_k"),
        ({"allocator": {"max_reductions": 2.5}}, "allocator.max_reductions"),
        ({"pid": {"max_dt_s": float("nan")}}, "pid.max_dt_s"),
        ({"pid": []}, "pid"),
        ({"cruise_surge_n": "fast"}, "cruise_surge_n"),
    ],
)
def test_bad_values_name_the_key(data, key) -> None:
    with pytest.raises(ConfigError) as info:
        ControllerConfig.from_dict(data)
    assert info.value.key == key
    assert repr(key) in str(info.value)
    assert isinstance(info.value, ValueError)


def test_direct_construction_validates_too() -> None:
    with pytest.raises(ConfigError, match="reduction_k"):
        AllocatorConfig(reduction_k=2.0)


def test_with_overrides() -> None:
    c = ControllerConfig().with_overrides({"pid.kp": 0.6, "planner.rule": "paper", "cruise_surge_n": 10})
    assert (c.pid.kp, c.planner.rule, c.cruise_surge_n) == (0.6, "paper", 10.0)
    with pytest.raises(ConfigError, match="pid.kz"):
        ControllerConfig().with_overrides({"pid.kz": 1.0})
    with pytest.raises(ConfigError, match="pid.kp"):
        ControllerConfig().with_overrides({"pid.kp": -1.0})


def test_configs_are_frozen_and_hashable() -> None:
    c = ControllerConfig()
    with pytest.raises(AttributeError):
        c.cruise_surge_n = 3.0  # type: ignore[misc]  # writing a frozen field is the point: it must raise
    assert hash(c) == hash(ControllerConfig())
