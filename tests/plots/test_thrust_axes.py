"""Thrust axes say the unit of the data (issue 23): newtons, normalised commands, PWM microseconds."""

from __future__ import annotations

import numpy as np
import pandas as pd

from uuvlab.logs.model import empty_table
from uuvlab.metrics.align import RunAxis
from uuvlab.plots.compare import CompareRun, thrust_axis
from uuvlab.plots.mission import thrust_figure


def _thrusters(values: list[float]) -> pd.DataFrame:
    n = len(values)
    frame = {c: np.zeros(n) for c in empty_table("thrusters").columns}
    frame.update(t_s=np.arange(n) / 10.0, saturated=np.zeros(n, bool), yaw_saturated=np.zeros(n, bool))
    for k in range(1, 5):
        frame[f"t{k}_n"] = np.asarray(values) * k
    return pd.DataFrame(frame)


def _y_title(fig) -> str:
    return str(fig.layout.yaxis.title.text)


def test_the_thrust_axis_names_the_unit_and_draws_the_newton_limit_on_newtons_only():
    control = empty_table("control")
    newtons = thrust_figure(control, _thrusters([1.0, -2.0, 3.0]), max_thrust_n=45.0)
    assert _y_title(newtons) == "thrust (N)" and len(newtons.layout.shapes) == 2
    commands = thrust_figure(control, _thrusters([0.1, -0.2]), max_thrust_n=45.0, thrust_unit="normalised")
    assert _y_title(commands) == "thrust command (normalised, -1..1)"
    assert not commands.layout.shapes  # 45 N lines beside commands in [-1, 1] would say nothing true
    assert str(commands.layout.title.text).startswith("Thrust commands T1..T4")
    pwm = thrust_figure(control, _thrusters([1500.0, 1600.0]), thrust_unit="pwm_us")
    assert _y_title(pwm) == "thrust command (PWM, µs)"


def test_the_compare_panel_names_one_unit_or_the_units_of_runs_that_differ():
    def run(unit: str) -> CompareRun:
        empty = pd.DataFrame()
        return CompareRun(unit, RunAxis(unit, "time", 0.0), empty, empty, empty, _thrusters([0.1]), thrust_unit=unit)

    assert thrust_axis([run("N"), run("N")]) == "thrust (N)"
    assert thrust_axis([run("normalised")]) == "thrust command (normalised, -1..1)"
    assert thrust_axis([run("N"), run("pwm_us")]) == "thrust, mixed units (N, µs)"
