"""Run a fixed, seeded event sequence through HeadingController and print every
output's repr. Standalone (stdlib + uuvlab.onboard) so any Python >= 3.8 can run it."""

import math
import random
import sys

from uuvlab.onboard import PROBES, ControllerConfig, HeadingController


def main() -> None:
    rng = random.Random(11)
    ctl = HeadingController(
        ControllerConfig.from_dict({"planner": {"rule": sys.argv[1] if len(sys.argv) > 1 else "geometric"}})
    )
    ctl.on_target(0, 325.0)
    heading = 310.0
    for k in range(400):
        t = k * 50_000_000
        heading = (heading + rng.uniform(-1.0, 1.5)) % 360.0
        print(repr(ctl.on_heading(t, heading)))
        if k % 2 == 0:
            for j, probe in enumerate(PROBES):
                r = 3.0 + 1.2 * math.sin(0.01 * k + j) + rng.gauss(0.0, 0.02)
                print(repr(ctl.on_range(t + (j + 1) * 5_000_000, probe, r, 0.2, 10.0)))


if __name__ == "__main__":
    main()
