"""The compiled engine (fastloop + kernel) against the event-queue simulator (ClosedLoop), record
for record: every message, stamp, log time and value the same bits, in the same order.

ClosedLoop is the reference: a heap of events, each handled by pure Python, and the engine the
live ROS vehicle runs. The compiled engine lays out the same events with numpy and integrates
in numba; nothing of it is shared with the reference except the onboard controller and the
thrust table (which both must call).
"""

from __future__ import annotations

from dataclasses import replace

import pytest

from uuvlab.onboard import ControllerConfig
from uuvlab.sim import SCENARIOS, get_scenario, simulate
from uuvlab.sim.fastloop import FastLoop
from uuvlab.sim.runner import ClosedLoop
from uuvlab.sim.scenarios import Scenario
from uuvlab.sim.simcolumns import supports

SUPPORTED = sorted(name for name, sc in SCENARIOS.items() if supports(sc))


def both(sc: Scenario, config: ControllerConfig | None = None) -> tuple[tuple, tuple]:
    """(reference records, compiled records) of one run."""
    return ClosedLoop(sc, config=config).run().records, FastLoop(sc, config=config).run().records()


def first_difference(a: tuple, b: tuple) -> str:
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            return f"record {i}: {x} != {y}"
    return f"lengths {len(a)} != {len(b)}"


@pytest.mark.parametrize("name", SUPPORTED)
def test_every_supported_scenario_gives_the_reference_records(name: str) -> None:
    ref, fast = both(get_scenario(name).with_options(duration_s=45.0))
    assert len(ref) > 1000
    assert ref == fast, first_difference(ref, fast)


@pytest.mark.parametrize(
    "overrides", [{"pid.kp": 0.8}, {"planner.planning_distance_m": 5.0}, {"pid.ki": 0.2, "allocator.max_thrust_n": 8.0}]
)
def test_what_if_settings_give_the_reference_records(overrides: dict) -> None:
    sc = get_scenario("pool-case-2").with_options(duration_s=40.0)
    ref, fast = both(sc, sc.controller_config().with_overrides(overrides))
    assert ref == fast, first_difference(ref, fast)


# Timing corners where the order of events on one nanosecond decides the run.
CORNERS = {
    "no latencies": {"transport_latency_s": 0.0, "compute_latency_s": 0.0},
    "no transport, slow node": {"transport_latency_s": 0.0, "compute_latency_s": 0.0125},
    "output later than the next compass reading": {"compute_latency_s": 0.07},
    "transport of a whole probe slot": {"transport_latency_s": 0.025},
    "target changes on sample instants": {"target_changes": ((10.0, 20.0), (10.05, 350.0), (20.0125, -30.0))},
    "gusts with a long correlation": {"gust_std_nm": 1.0, "gust_time_constant_s": 20.0},
    "coarse integration step": {"internal_step_s": 0.05},
    "another seed and start": {"seed": 77, "start_offset_m": 1.2, "initial_heading_deg": 350.0},
}


@pytest.mark.parametrize("corner", sorted(CORNERS))
def test_timing_corners_give_the_reference_records(corner: str) -> None:
    sc = replace(get_scenario("pool-case-1"), duration_s=30.0, **CORNERS[corner])
    ref, fast = both(sc)
    assert ref == fast, first_difference(ref, fast)


def test_bent_tunnel_with_a_current_gives_the_reference_records() -> None:
    # The bend scenario's axis-following target is not supported; a fixed target is, and the
    # current is then looked up on the nearest segment at every step.
    sc = replace(get_scenario("tunnel-bend"), target_follows_axis=False, duration_s=60.0, current_cross_mps=0.05)
    ref, fast = both(sc)
    assert ref == fast, first_difference(ref, fast)


LATE_TARGET = replace(get_scenario("pool-calm"), duration_s=5.0, target_changes=((60.0, 10.0),))


@pytest.mark.parametrize("sc", [get_scenario("pool-recorder-jitter"), get_scenario("tunnel-bend"), LATE_TARGET])
def test_unsupported_scenarios_run_in_the_event_queue(sc: Scenario) -> None:
    assert not supports(sc)
    run = simulate(sc, duration_s=5.0)
    assert run.scenario.duration_s == 5.0
    assert run.columns is None
    assert run.records == ClosedLoop(sc.with_options(duration_s=5.0)).run().records


def test_the_python_engine_can_be_chosen(monkeypatch: pytest.MonkeyPatch) -> None:
    sc = get_scenario("paper-case-2")
    fast = simulate(sc, duration_s=10.0)
    monkeypatch.setenv("UUVLAB_SIM_ENGINE", "python")
    slow = simulate(sc, duration_s=10.0)
    assert fast.columns is not None and slow.columns is None
    assert fast.records == slow.records
