"""Cost of one HeadingController event: on_range and on_heading, 100k calls each.

Target (issue 2): p99 under 50 us on this machine, so the node is never the
bottleneck at 10-50 Hz on the vehicle. Baseline measured in the same run: the
cost of the timer pair itself around an empty call (the floor of the method).
"""

from __future__ import annotations

import math
import random
import statistics
import time

from uuvlab.onboard import PROBES, ControllerConfig, HeadingController

N = 100_000
TARGET_P99_US = 50.0


def percentile(xs: list[int], q: float) -> float:
    """The ``q`` quantile of ``xs`` (nearest rank, no interpolation)."""
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]


def main() -> None:
    """Time both event kinds over a synthetic run and print the medians, p99s and the verdict."""
    rng = random.Random(5)
    ctl = HeadingController(ControllerConfig(initial_target_heading_deg=0.0))
    ns = time.perf_counter_ns
    t_range: list[int] = []
    t_frame: list[int] = []
    t_heading: list[int] = []
    t_empty: list[int] = []

    def empty(*_a: object) -> None:
        return None

    heading = 350.0
    for k in range(N // 4 * 4):
        stamp = k * 25_000_000
        probe = PROBES[k % 4]
        r = 3.0 + 0.8 * math.sin(k * 1e-4 + k % 4) + rng.gauss(0, 0.02)
        t0 = ns()
        plan = ctl.on_range(stamp, probe, r, 0.2, 10.0)
        t1 = ns()
        (t_frame if plan is not None else t_range).append(t1 - t0)
        heading = (heading + rng.gauss(0, 0.2)) % 360.0
        t0 = ns()
        ctl.on_heading(stamp + 1, heading)
        t1 = ns()
        t_heading.append(t1 - t0)
        t0 = ns()
        empty(stamp, probe, r, 0.2, 10.0)
        t1 = ns()
        t_empty.append(t1 - t0)

    def row(name: str, xs: list[int]) -> str:
        return (
            f"{name:<28} n={len(xs):>6}  median {statistics.median(xs) / 1e3:6.2f} us  "
            f"p99 {percentile(xs, 0.99) / 1e3:6.2f} us  max {max(xs) / 1e3:8.2f} us"
        )

    all_range = t_range + t_frame
    print(row("on_range (all calls)", all_range))
    print(row("on_range completing a frame", t_frame))
    print(row("on_range buffering", t_range))
    print(row("on_heading", t_heading))
    print(row("baseline: timed empty call", t_empty))
    worst = max(percentile(all_range, 0.99), percentile(t_heading, 0.99)) / 1e3
    verdict = "MET" if worst < TARGET_P99_US else "MISSED"
    print(f"target: p99 < {TARGET_P99_US:.0f} us per call -> worst p99 {worst:.2f} us: {verdict}")


if __name__ == "__main__":
    main()
