"""Ensemble worlds: the identified yaw parameters drawn from their 95 % confidence region.

Each parameter is drawn independently from a normal law whose 95 % interval is the
identified one (sigma = half-width / 1.96), kept inside that interval: the band of
Table 6 figures then shows what the identification leaves open. The draw moves the
world's yaw row relative to the identified values, so a world that maps the model
onto the vehicle in its own way (added inertia apart, say) keeps that mapping.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from uuvlab.sim.scenarios import Scenario

_Z95 = 1.959963984540054


def draw(estimate: Any, rng: np.random.Generator) -> float:
    """One value of an ``Estimate`` (value, ci95_lo, ci95_hi) within its interval."""
    value, lo, hi = float(estimate.value), float(estimate.ci95_lo), float(estimate.ci95_hi)
    if not (np.isfinite(lo) and np.isfinite(hi)) or hi <= lo:
        return value
    sigma = (hi - lo) / (2.0 * _Z95)
    return float(np.clip(value + sigma * rng.standard_normal(), lo, hi))


def draw_vehicle(scenario: Scenario, model: Any, rng: np.random.Generator) -> Scenario:
    """``scenario`` with M_psi, N_r, N_r|r| and the constant disturbance drawn from ``model``'s intervals."""
    v = scenario.vehicle
    m_psi = draw(model.yaw_inertia_kgm2, rng)
    scale = m_psi / float(model.yaw_inertia_kgm2.value) if float(model.yaw_inertia_kgm2.value) > 0 else 1.0
    lin = draw(model.yaw_damping_linear, rng) - float(model.yaw_damping_linear.value)
    quad = draw(model.yaw_damping_quadratic, rng) - float(model.yaw_damping_quadratic.value)
    dist = draw(model.disturbance_moment_nm, rng) - float(model.disturbance_moment_nm.value)
    vehicle = replace(
        v,
        yaw_inertia_kgm2=v.m_psi * scale - v.added_inertia_yaw_kgm2,
        linear_damping_yaw=max(0.0, v.linear_damping_yaw + lin),
        quadratic_damping_yaw=max(0.0, v.quadratic_damping_yaw + quad),
    )
    return replace(scenario, vehicle=vehicle, yaw_disturbance_nm=scenario.yaw_disturbance_nm + dist)
