"""A scripted run of the onboard controller: no simulation, just known poses.

The vehicle's pose in a straight tunnel is scripted (it closes in on the axis
while its heading swings back to the tunnel direction); the four probe ranges
are ray-cast from each pose, fed to ``HeadingController`` as the vehicle's
sensor callbacks would, and every plan and thrust command is printed.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TextIO

from uuvlab.onboard import PROBES, ControllerConfig, HeadingController

_NS = 1_000_000_000


@dataclass(frozen=True)
class Pose:
    """Stern position across the tunnel (m, + right) and the heading deviation (deg, + right)."""

    t_s: float
    stern_x_m: float
    deviation_deg: float


def scripted_poses(steps: int = 40, dt_s: float = 0.1) -> list[Pose]:
    """Start 1 m left of the axis, bow 10 deg left; converge on the axis."""
    out = []
    for k in range(steps):
        f = k / max(steps - 1, 1)
        out.append(Pose(k * dt_s, -1.0 + 0.8 * f, -10.0 + 12.0 * f * (1.0 - 0.5 * f)))
    return out


def probe_ranges(pose: Pose, half_width_m: float, separation_m: float) -> list[float]:
    """Ranges of bow_right, stern_right, bow_left, stern_left in a straight tunnel."""
    a = math.radians(pose.deviation_deg)  # + right; the planner's alpha1 is + left
    stern_x = pose.stern_x_m
    bow_x = stern_x + separation_m * math.sin(a)
    c = math.cos(a)
    return [
        (half_width_m - bow_x) / c,
        (half_width_m - stern_x) / c,
        (half_width_m + bow_x) / c,
        (half_width_m + stern_x) / c,
    ]


def run_demo(out: TextIO, target_deg: float = 0.0) -> None:
    """Drive the controller over the scripted poses and print a table."""
    config = ControllerConfig(initial_target_heading_deg=target_deg)
    ctl = HeadingController(config)
    pc = config.planner
    out.write(
        "uuvlab demo: scripted poses in a straight tunnel (R = "
        f"{pc.tunnel_half_width_m} m, d = {pc.probe_separation_m} m, p = {pc.planning_distance_m} m)\n"
    )
    out.write(
        f"{'t s':>5} {'l1':>5} {'l2':>5} {'l3':>5} {'l4':>5} {'status':>8} {'a1':>7} {'a3':>7} "
        f"{'phi_d':>7} {'err':>7} {'N Nm':>7} {'T1':>6} {'T2':>6} {'T3':>6} {'T4':>6} sat\n"
    )
    for row in _rows(ctl, config, target_deg):
        out.write(row + "\n")


def _rows(ctl: HeadingController, config: ControllerConfig, target_deg: float) -> Iterator[str]:
    pc = config.planner
    for pose in scripted_poses():
        t_ns = round(pose.t_s * _NS)
        heading = (target_deg + pose.deviation_deg) % 360.0
        result = ctl.on_heading(t_ns, heading)
        ranges = probe_ranges(pose, pc.tunnel_half_width_m, pc.probe_separation_m)
        plan = None
        for k, (probe, rng) in enumerate(zip(PROBES, ranges)):
            plan = ctl.on_range(t_ns + (k + 1) * 5_000_000, probe, rng, pc.min_range_m, pc.max_range_m) or plan
        if result is None or plan is None:
            continue
        control, cmd = result
        t1, t2, t3, t4 = cmd.thrust_n
        yield (
            f"{pose.t_s:5.1f} {ranges[0]:5.2f} {ranges[1]:5.2f} {ranges[2]:5.2f} {ranges[3]:5.2f} "
            f"{plan.status:>8} {plan.alpha1_deg:7.2f} {plan.alpha3_deg:7.2f} {plan.desired_heading_deg:7.2f} "
            f"{control.error_deg:7.2f} {control.yaw_moment_nm:7.2f} {t1:6.1f} {t2:6.1f} {t3:6.1f} {t4:6.1f} "
            f"{'yes' if cmd.saturated else 'no'}"
        )
