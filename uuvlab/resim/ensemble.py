"""Ensemble worlds: the identified yaw parameters drawn from their 95 % confidence region.

The four parameters are drawn jointly from the identification's normal law (its
covariance, ``identify.draw_parameters``): N_r and N_r|r| are strongly anti-correlated,
so independent draws would give damping curves the data rule out and a band too wide.
The band of Table 6 figures then shows what the identification leaves open. The draw moves the
world's yaw row relative to the identified values, so a world that maps the model
onto the vehicle in its own way (added inertia apart, say) keeps that mapping.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from uuvlab.resim.identify import ESTIMATES, draw_parameters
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
    if getattr(model, "covariance", None):
        m_psi, n_r, n_rr, n_0 = draw_parameters(model, rng)
    else:  # a model without a covariance (stated, not fitted): each interval on its own
        m_psi, n_r, n_rr, n_0 = (draw(getattr(model, name), rng) for name in ESTIMATES)
    scale = m_psi / float(model.yaw_inertia_kgm2.value) if float(model.yaw_inertia_kgm2.value) > 0 else 1.0
    lin = n_r - float(model.yaw_damping_linear.value)
    quad = n_rr - float(model.yaw_damping_quadratic.value)
    dist = n_0 - float(model.disturbance_moment_nm.value)
    vehicle = replace(
        v,
        yaw_inertia_kgm2=v.m_psi * scale - v.added_inertia_yaw_kgm2,
        linear_damping_yaw=max(0.0, v.linear_damping_yaw + lin),
        quadratic_damping_yaw=max(0.0, v.quadratic_damping_yaw + quad),
    )
    return replace(scenario, vehicle=vehicle, yaw_disturbance_nm=scenario.yaw_disturbance_nm + dist)
