"""Calibration of ``world="log"`` (issue 23): does the verdict say how far to trust the what-if?

Own-vehicle logs are simulated, then written as a real vehicle would record them: without the
scenario in /uuvlab/config and without the simulator's ground truth (/sim/*). Each is
re-simulated with ``world="log"`` for what-ifs on kp, kd and the planning distance; the truth
is the simulator re-run with the what-if over 8 noise seeds (their mean). Per verdict it prints
the coverage (the truth mean inside the estimate's band) and the worst error (|estimate - truth
mean| against the figure's CLOSE bound), and checks the targets:

- CLOSE => coverage >= 90 % and no figure off by more than its CLOSE bound;
- POOR only where a log's coverage < 80 % or an error exceeds the bound (else POOR is over-cautious).

Then the speed of ``world="log"`` (identification, validation, the runs) against ``replay()`` of
the same log, both timed in this run (best of ``--rounds``, CPU seconds of this process): target
within 6x.

    .venv/bin/python bench/resim_calibration.py [--quick] [--seeds 8] [--ensemble 4]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
from typing import Any

TABLE6 = ("max_abs_deviation_deg", "mean_deviation_deg", "std_deviation_deg")
WHATIFS: tuple[dict[str, Any], ...] = (
    {"pid.kp": 0.35},
    {"pid.kp": 0.8},
    {"pid.kd": 0.35},
    {"planner.planning_distance_m": 5.0},
)


@dataclass(frozen=True)
class Case:
    """One own-vehicle log: a named scenario, changed."""

    label: str
    scenario: str
    changes: dict[str, Any]


def cases(quick: bool) -> list[Case]:
    """The logs of the calibration (``--quick``: three of them)."""
    from uuvlab.sim.sensors import CompassModel
    from uuvlab.sim.vehicle import VehicleParams

    heavy = VehicleParams(yaw_inertia_kgm2=VehicleParams().yaw_inertia_kgm2 * 1.5)
    out = [
        Case("paper-case-2", "paper-case-2", {}),
        Case("pool-case-1", "pool-case-1", {}),
        Case("pool-short-30s", "pool-case-2", {"duration_s": 30.0}),
        Case("pool-cross-current", "pool-cross-current", {}),
        Case("tunnel-bend", "tunnel-bend", {}),
        Case("pool-heavier-1.5x", "pool-case-3", {"vehicle": heavy}),
        Case("pool-noisy-compass-1deg", "pool-case-1", {"compass": CompassModel(noise_std_deg=1.0), "seed": 21}),
        Case("paper-case-1", "paper-case-1", {}),
    ]
    return out[:3] if quick else out


def recorded_log(case: Case, root: Path) -> Any:
    """The case simulated and written without its scenario and without /sim/* (as a real vehicle records)."""
    import json

    from uuvlab.logs import open_log
    from uuvlab.logs.contract import ConfigText
    from uuvlab.logs.writers import write_log
    from uuvlab.onboard.topics import CONFIG_TOPIC
    from uuvlab.sim import get_scenario, simulate

    sc = replace(get_scenario(case.scenario), **case.changes)
    records = []
    for r in simulate(sc).records:
        if r.topic.startswith("/sim/"):
            continue
        if r.topic == CONFIG_TOPIC and isinstance(r.message, ConfigText):
            doc = json.loads(r.message.json)
            doc.pop("scenario", None)
            r = replace(r, message=ConfigText(json.dumps(doc, sort_keys=True)))
        records.append(r)
    path = write_log(records, root / f"{case.label}.mcap", "mcap")
    return sc, open_log(path, cache=False)


def scenario_log(sc: Any, path: Path) -> Any:
    """``sc`` simulated and written with everything (its scenario: the recorded-scenario world)."""
    from uuvlab.logs import open_log
    from uuvlab.logs.writers import write_log
    from uuvlab.sim import simulate

    return open_log(write_log(list(simulate(sc).records), path, "mcap"), cache=False)


def truth(sc: Any, overrides: dict[str, Any], seeds: int) -> dict[str, float]:
    """The what-if's Table 6, mean over ``seeds`` noise seeds of the simulator's own world."""
    from uuvlab.resim.api import simulated_run

    cfg = sc.controller_config().with_overrides(overrides)
    rows = [
        simulated_run("truth", replace(sc, seed=sc.seed + 100 * k), cfg, None, "truth").table6 for k in range(seeds)
    ]
    return {k: sum(float(r[k]) for r in rows) / len(rows) for k in TABLE6}


def calibrate(args: argparse.Namespace) -> list[dict[str, Any]]:
    """Every (log, what-if) row: verdict, per figure the estimate, band, truth, error and bound."""
    from uuvlab.resim import resim
    from uuvlab.resim.credibility import CLOSE_BOUNDS
    from uuvlab.resim.errors import UnusableLogError

    rows: list[dict[str, Any]] = []
    whatifs = WHATIFS[:2] if args.quick else WHATIFS
    with tempfile.TemporaryDirectory() as tmp:
        for case in cases(args.quick):
            sc, log = recorded_log(case, Path(tmp))
            for what in whatifs:
                try:
                    r = resim(log, what, world="log", ensemble=args.ensemble)
                except UnusableLogError as err:
                    print(f"  {case.label:<24} {what}: refused: {err}")
                    continue
                true = truth(sc, what, args.seeds)
                band = r.estimate_band
                for k in TABLE6:
                    lo, hi = band[k]
                    rows.append(
                        {
                            "log": case.label, "whatif": what, "verdict": str(r.credibility.verdict), "figure": k,
                            "estimate": r.estimate[k], "lo": lo, "hi": hi, "truth": true[k],
                            "error": abs(r.estimate[k] - true[k]), "bound": CLOSE_BOUNDS[k],
                            "covered": lo <= true[k] <= hi,
                        }
                    )  # fmt: skip
                figs = [x for x in rows if x["log"] == case.label and x["whatif"] == what]
                held = sum(x["covered"] for x in figs)
                worst = max(x["error"] / x["bound"] for x in figs)
                print(
                    f"  {case.label:<24} {_what(what):<32} {r.credibility.verdict:<5} covered {held}/3, "
                    f"worst error {worst:.2f} of its bound; std est {r.estimate['std_deviation_deg']:.3f} "
                    f"truth {true['std_deviation_deg']:.3f}"
                )
                for reason in r.credibility.reasons:
                    print(f"      not CLOSE: {reason[:150]}")
    return rows


def _what(what: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in what.items())


def summary(rows: list[dict[str, Any]]) -> bool:
    """Coverage and worst error per verdict, and the targets; True when they hold."""
    ok = True
    for verdict in ("EXACT", "CLOSE", "POOR"):
        got = [x for x in rows if x["verdict"] == verdict]
        if not got:
            continue
        cov = 100.0 * sum(x["covered"] for x in got) / len(got)
        worst = max(got, key=lambda x: x["error"] / x["bound"])
        over = sum(x["error"] > x["bound"] for x in got)
        print(
            f"{verdict}: {len(got)} figures, coverage {cov:.0f} %, {over} off by more than their CLOSE bound; "
            f"worst {worst['figure']} {worst['error']:.3f} deg (bound {worst['bound']:g}) on {worst['log']} "
            f"{_what(worst['whatif'])}"
        )
        if verdict == "CLOSE" and (cov < 90.0 or over):
            print("  target missed: CLOSE needs coverage >= 90 % and no error beyond its bound")
            ok = False
    poor_logs = {(x["log"], _what(x["whatif"])) for x in rows if x["verdict"] == "POOR"}
    cautious = []
    for key in sorted(poor_logs):
        figs = [x for x in rows if (x["log"], _what(x["whatif"])) == key]
        cov = sum(x["covered"] for x in figs) / len(figs)
        if cov >= 0.8 and not any(x["error"] > x["bound"] for x in figs):
            cautious.append(key)
    print(
        f"POOR where coverage >= 80 % and every error within its bound (over-cautious): {len(cautious)} of {len(poor_logs)}"
    )
    for key in cautious:
        print(f"  {key[0]} {key[1]}")
    if cautious:
        print("  target missed: POOR only where coverage < 80 % or an error exceeds its bound")
    return ok and not cautious


def best_cpu(fn: Callable[[], Any], rounds: int) -> float:
    """The least CPU seconds of ``rounds`` calls."""
    best = 1e18
    for _ in range(rounds):
        c = time.process_time()
        fn()
        best = min(best, time.process_time() - c)
    return best


def speed(args: argparse.Namespace) -> bool:
    """world="log" (identification + validation + baseline + what-if) against replay() of the same log;
    True when within 6x."""
    from uuvlab.replay import replay
    from uuvlab.resim import resim
    from uuvlab.resim.identify import identify_yaw

    durations = (60.0,) if args.quick else (60.0, 300.0)
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        for duration in durations:
            case = Case(f"pool-{duration:.0f}s", "pool-long", {"duration_s": duration})
            sc, log = recorded_log(case, Path(tmp))
            sc_log = scenario_log(sc, Path(tmp) / f"{case.label}-scenario.mcap")
            resim(log, {"pid.kp": 0.8}, world="log")  # warm: compiled kernels, imports
            rep = best_cpu(partial(replay, log), args.rounds)
            ident = best_cpu(partial(identify_yaw, log), args.rounds)
            full = best_cpu(partial(resim, log, {"pid.kp": 0.8}, world="log"), args.rounds)
            point = best_cpu(partial(resim, log, {"pid.kp": 0.8}, world="log", surge_mps=(0.48, 0.48)), args.rounds)
            scen = best_cpu(partial(resim, sc_log, {"pid.kp": 0.8}), args.rounds)
            print(
                f"{duration:4.0f} s log: replay() {rep:.3f} s CPU (the baseline); world=log resim {full:.3f} s "
                f"= {full / rep:.1f}x replay (target <= 6x); with a point surge prior (no ends to re-simulate) "
                f"{point:.3f} s = {point / rep:.1f}x; identification {ident:.3f} s = {ident / rep:.1f}x; "
                f"the scenario world {scen:.3f} s = {scen / rep:.1f}x"
            )
            ok = ok and full <= 6.0 * rep
    return ok


def main() -> None:
    """Parse the options, run the calibration and the speed check."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    p.add_argument("--quick", action="store_true", help="three logs, two what-ifs, 4 seeds, ensemble 2")
    p.add_argument("--seeds", type=int, default=8, help="noise seeds of the truth (default 8)")
    p.add_argument("--ensemble", type=int, default=4, help="ensemble pairs of each resim (default 4)")
    p.add_argument("--rounds", type=int, default=2, help="timing rounds (best of)")
    args = p.parse_args()
    if args.quick:
        args.seeds, args.ensemble = min(args.seeds, 4), min(args.ensemble, 2)
    t0 = time.perf_counter()
    print(f"calibration: {args.seeds} truth seeds, ensemble {args.ensemble}, world=log without ground truth")
    rows = calibrate(args)
    held = summary(rows)
    held = speed(args) and held
    print(f"targets {'met' if held else 'MISSED'}; {time.perf_counter() - t0:.0f} s wall")


if __name__ == "__main__":
    main()
