"""Simulator speed: one hour of paper-case-1, the old inner loop, the tuned one and the compiled engine, and the ratio to replay.

The compiled engine (``uuvlab.sim.fastloop``, what ``simulate`` runs) is timed as
re-simulation uses it (columns) and with the records built; its records must be
those of ``ClosedLoop`` (checked, bit for bit). The old path is the simulator's inner loop as it was before issue 13 (a
generic RK4 over 6-tuples, a derivative function per stage, a VehicleState
per step, the cyclic collector running), kept here only as the reference:
``ClosedLoop`` with its ``advance`` replaced by that code. Both runs must give
the same records (checked, bit for bit). The new run's log is written to MCAP, read back, and ``uuvlab.replay.replay``
(re-run and comparison) timed on it in the same run: the issue's figure is the
simulation as a multiple of that replay.

    .venv/bin/python bench/simulate.py [--hours 1]
"""

from __future__ import annotations

import argparse
import gc
import math
import tempfile
from pathlib import Path

from _timing import best_of  # bench/ is on sys.path when a benchmark runs as a script

from uuvlab.onboard import wrap360
from uuvlab.sim.fastloop import FastLoop
from uuvlab.sim.runner import _NS, ClosedLoop
from uuvlab.sim.vehicle import VehicleParams, VehicleState, body_accelerations

Vec6 = tuple[float, float, float, float, float, float]


def _old_rk4_step(
    p: VehicleParams,
    state: VehicleState,
    h: float,
    wrench: tuple[float, float, float],
    current_en: tuple[float, float],
    hold: float,
) -> VehicleState:
    """The pre-issue-13 ``rk4_step``, verbatim in its arithmetic."""

    def f(s: Vec6) -> Vec6:
        _x, _y, psi, u, v, r = s
        du, dv, dr = body_accelerations(p, u, v, r, *wrench)
        if hold == hold:
            du = dv = 0.0
        c, sn = math.cos(psi), math.sin(psi)
        return (u * sn + v * c + current_en[0], u * c - v * sn + current_en[1], r, du, dv, dr)

    def along(s: Vec6, c: float, k: Vec6) -> Vec6:
        return (s[0] + c * k[0], s[1] + c * k[1], s[2] + c * k[2], s[3] + c * k[3], s[4] + c * k[4], s[5] + c * k[5])

    s0: Vec6 = (
        state.x_m,
        state.y_m,
        math.radians(state.heading_deg),
        state.surge_mps,
        state.sway_mps,
        state.yaw_rate_rps,
    )
    if hold == hold:
        s0 = (s0[0], s0[1], s0[2], hold, 0.0, s0[5])
    half = 0.5 * h
    k1 = f(s0)
    k2 = f(along(s0, half, k1))
    k3 = f(along(s0, half, k2))
    k4 = f(along(s0, h, k3))
    s1 = tuple(a + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4) for a, b1, b2, b3, b4 in zip(s0, k1, k2, k3, k4))
    return VehicleState(s1[0], s1[1], wrap360(math.degrees(s1[2])), s1[3], s1[4], s1[5])


class OldLoop(ClosedLoop):
    """The closed loop with the old ``advance`` (a VehicleState and a current look-up per step)."""

    def _loop(self) -> None:
        # The old loop ran with the cyclic collector on; ``run`` now pauses it.
        gc.enable()
        super()._loop()

    def advance(self, to_ns: int) -> None:
        while self.now_ns < to_ns:
            cell = self.now_ns // self.step_ns
            stop = min(to_ns, (cell + 1) * self.step_ns)
            fx, fy, n = self.wrench
            w = (fx, fy, n + self.gusts.at(cell))
            self.state = _old_rk4_step(
                self.sc.vehicle, self.state, (stop - self.now_ns) / _NS, w, self.current_en(), self.hold
            )
            self.now_ns = stop


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=1.0)
    ap.add_argument("--scenario", default="paper-case-1")
    args = ap.parse_args()

    from uuvlab.logs import open_log
    from uuvlab.logs.writers import write_log
    from uuvlab.replay import replay
    from uuvlab.sim.scenarios import get_scenario

    sc = get_scenario(args.scenario).with_options(duration_s=args.hours * 3600.0)
    per_h = 1.0 / args.hours
    old_s, old = best_of(1, lambda: OldLoop(sc).run())
    new_s, new = best_of(1, lambda: ClosedLoop(sc).run())
    FastLoop(sc.with_options(duration_s=1.0)).run()  # compiled (or loaded from numba's cache) before timing
    fast_s, cols = best_of(1, lambda: FastLoop(sc).run())
    rec_s, fast_records = best_of(1, cols.records)
    same = old.records == new.records
    fast_same = fast_records == new.records
    print(f"{args.scenario}, {args.hours:g} h simulated, {len(new.records)} records")
    print(f"  old inner loop (reference): {old_s * per_h:6.1f} s per simulated hour")
    print(f"  new inner loop (uuvlab):    {new_s * per_h:6.1f} s per simulated hour   ({old_s / new_s:.2f}x faster)")
    print(f"  records identical, bit for bit: {same}")
    print(
        f"  compiled engine (fastloop):  {fast_s * per_h:6.1f} s per simulated hour as columns, "
        f"{(fast_s + rec_s) * per_h:.1f} s with the records ({new_s / fast_s:.1f}x the tuned loop); "
        f"records identical to ClosedLoop's: {fast_same}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        path = write_log(new.records, Path(tmp) / "hour.mcap", "mcap")
        log = open_log(path, cache=False)
        rep_s, _result = best_of(1, lambda: replay(log))
    print(f"  replay() of the produced log: {rep_s * per_h:6.1f} s per hour of log")
    print(f"  simulate / replay: old {old_s / rep_s:.1f}x, new {new_s / rep_s:.1f}x, compiled {fast_s / rep_s:.1f}x")
    if not (same and fast_same):
        raise SystemExit("an engine changed the records")


if __name__ == "__main__":
    main()
