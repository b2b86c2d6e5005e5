"""``resim``: the recorded config (baseline) and a what-if, in closed loop, in the log's world."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from uuvlab.errors import ConfigError
from uuvlab.metrics.errors import MetricsError
from uuvlab.metrics.score import RunScore, ScoreSettings, score_run
from uuvlab.onboard import ControllerConfig
from uuvlab.replay.engine import log_name
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import Scenario

from .credibility import TABLE6_FIGURES, Credibility, calibrated, judge, with_swing
from .ensemble import draw_vehicle
from .errors import ResimError, UnusableLogError
from .memlog import log_of_run
from .priors import with_surge
from .result import TABLE6_KEYS, ResimResult, ResimRun
from .world import World, world_of

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog


def _score(log: MissionLog, settings: ScoreSettings | None, name: str, what: str) -> RunScore:
    """``score_run`` of one run; a run that cannot be scored is an unusable log, said in one line."""
    try:
        return score_run(log, settings=settings)
    except MetricsError as err:
        raise UnusableLogError(name, f"the {what} cannot be scored: {err.problem}") from err  # the name, once


def simulated_run(
    label: str, scenario: Scenario, config: ControllerConfig, settings: ScoreSettings | None, name: str
) -> ResimRun:
    """Simulate ``scenario`` with ``config`` and score it as a log read back would be."""
    run = simulate(scenario, config=config)
    log = log_of_run(run, f"{name} [{label}]")
    return ResimRun(label, log, _score(log, settings, name, label), config, run)


def whatif_config(
    base: ControllerConfig, config: ControllerConfig | None, overrides: Mapping[str, Any] | None, name: str
) -> ControllerConfig:
    """``config`` (or the baseline's) with ``overrides``; a bad key or value is a ``ResimError``."""
    used = config if config is not None else base
    if not overrides:
        return used
    try:
        return used.with_overrides(overrides)
    except (ConfigError, ValueError, TypeError) as err:
        raise ResimError(f"{name}: what-if settings refused: {err}") from err


def ensemble_seeds(seed: int, n: int) -> tuple[int, ...]:
    """``n`` fresh noise seeds derived from ``seed`` (the same ``seed`` and ``n`` give the same ones)."""
    state = np.random.SeedSequence([int(seed), 13]).generate_state(n, dtype=np.uint32)
    return tuple(int(s) for s in state)


def ensemble_scenario(world: World, scenario: Scenario, index: int, seed: int) -> Scenario:
    """The world of one ensemble run: fresh noise seed, and yaw parameters drawn from the
    model's 95 % region when the world was identified from the log, and the surge speed drawn
    (uniformly) over its prior when the log cannot tell it."""
    drawn = replace(scenario, seed=seed)
    if world.model is None:
        return drawn
    rng = np.random.default_rng([seed, index])
    drawn = draw_vehicle(drawn, world.model, rng)
    prior = world.surge
    if prior is not None and prior.spans:
        drawn = with_surge(drawn, float(rng.uniform(prior.lo_mps, prior.hi_mps)))
    return drawn


def run_ensemble(
    world: World,
    scenario: Scenario,
    seeds: tuple[int, ...],
    configs: tuple[ControllerConfig, ControllerConfig],
    settings: ScoreSettings | None,
    name: str,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Table 6 of each ensemble pair: (what-ifs, baselines), each pair in its own drawn world."""
    base_cfg, what_cfg = configs
    band: list[dict[str, Any]] = []
    bases: list[dict[str, Any]] = []
    for i, s in enumerate(seeds):
        drawn = ensemble_scenario(world, scenario, i, s)
        run = simulated_run(f"ensemble-{i + 1}", drawn, what_cfg, settings, name)
        band.append({k: run.score.figures[k] for k in TABLE6_KEYS})
        if what_cfg == base_cfg:
            bases.append(band[-1])
        else:
            base = simulated_run(f"ensemble-{i + 1} baseline", drawn, base_cfg, settings, name)
            bases.append({k: base.score.figures[k] for k in TABLE6_KEYS})
    return band, bases


@dataclass(frozen=True, eq=False)
class Baseline:
    """What every what-if of one log shares: the world, the recording's run, the baseline, the credibility."""

    world: World
    scenario: Scenario
    config: ControllerConfig
    recorded: ResimRun
    baseline: ResimRun
    credibility: Credibility
    #: the baseline at each end of the surge prior (speed, its scenario, the run): the swing's other halves
    ends: tuple[tuple[float, Scenario, ResimRun], ...] = ()

    @classmethod
    def of(cls, result: ResimResult) -> Baseline:
        """The shared part of a result, to re-simulate further settings without repeating it."""
        scenario = replace(result.world.scenario, seed=result.seed)
        config = result.baseline.config or scenario.controller_config()
        return cls(
            result.world,
            scenario,
            config,
            result.recorded,
            result.baseline,
            result.base_credibility,
            result.baseline_ends,
        )


def baseline_of(
    log: MissionLog, world: str, seed: int | None, settings: ScoreSettings | None, name: str, **options: Any
) -> Baseline:
    """The world of ``log``, its recording scored, the baseline simulated and judged against it.

    ``options`` go to ``world_of`` (``use_ground_truth``, ``surge_mps``, ``thrust_n_per_unit``)."""
    recorded_score = _score(log, settings, name, "recording")
    if not recorded_score.evaluated:
        # a recording with nothing Table 6 can judge (flown in MANUAL, a window too short) gives no
        # baseline to compare a world with: a refusal with the reason, not a verdict on no numbers
        reason = recorded_score.figures["not_evaluated_reason"]
        raise UnusableLogError(name, f"the recording's Table 6 is NOT EVALUATED: {reason}")
    used_world = world_of(log, world, name, **options)
    if used_world.kind == "log" and any(_missing(recorded_score.figures.get(k)) for k in TABLE6_FIGURES):
        raise UnusableLogError(
            name,
            "the recording scores nothing (no Table 6: its heading never settles in the band of its target, "
            "as on a tracking reference), so there is no run to carry a what-if onto (`uuvlab score LOG` says why)",
        )
    scenario = used_world.scenario if seed is None else replace(used_world.scenario, seed=int(seed))
    base_cfg = log.controller_config() or scenario.controller_config()
    baseline = simulated_run("baseline", scenario, base_cfg, settings, name)
    recorded = ResimRun("recorded", log, recorded_score, log.controller_config())
    cred = judge(log, baseline.log, recorded.table6, baseline.table6)
    cred = calibrated(cred, used_world.validation, used_world.controller)
    ends: list[tuple[float, Scenario, ResimRun]] = []
    prior = used_world.surge
    if prior is not None and prior.spans:
        for speed in (prior.lo_mps, prior.hi_mps):
            sc = with_surge(scenario, speed)
            ends.append((speed, sc, simulated_run(f"baseline at {speed:.3f} m/s", sc, base_cfg, settings, name)))
    return Baseline(used_world, scenario, base_cfg, recorded, baseline, cred, tuple(ends))


def _missing(value: Any) -> bool:
    return value is None or (isinstance(value, float) and not np.isfinite(value))


def surge_ends(
    b: Baseline, what_cfg: ControllerConfig, settings: ScoreSettings | None, name: str
) -> tuple[dict[str, Any], ...]:
    """The what-if at each end of the surge prior: speed, its baseline's and its what-if's Table 6."""
    out = []
    for speed, sc, base in b.ends:
        what = (
            base if what_cfg == b.config else simulated_run(f"whatif at {speed:.3f} m/s", sc, what_cfg, settings, name)
        )
        out.append({"surge_mps": speed, "baseline": dict(base.table6), "whatif": dict(what.table6)})
    return tuple(out)


def swing_credibility(b: Baseline, whatif: ResimRun, ends: tuple[dict[str, Any], ...]) -> Credibility:
    """The baseline's credibility with this what-if's swing over the surge prior (unchanged without one)."""
    if not ends:
        return b.credibility
    effect = {k: float(whatif.table6[k]) - float(b.baseline.table6[k]) for k in TABLE6_FIGURES}
    return with_swing(b.credibility, effect_swing(effect, ends), "surge prior " + b.world.surge.describe())


def effect_swing(effect: dict[str, float], ends: tuple[dict[str, Any], ...]) -> dict[str, float]:
    """Per Table 6 figure, max - min of the what-if's effect (what-if - baseline) over the prior's
    centre and its ends."""
    out = {}
    for k in TABLE6_FIGURES:
        vals = [effect[k]] + [float(e["whatif"][k]) - float(e["baseline"][k]) for e in ends]
        finite = [v for v in vals if np.isfinite(v)]
        out[k] = (max(finite) - min(finite)) if finite else 0.0
    return out


def resim(
    log: MissionLog,
    overrides: Mapping[str, Any] | None = None,
    config: ControllerConfig | None = None,
    *,
    world: str = "auto",
    ensemble: int = 0,
    seed: int | None = None,
    settings: ScoreSettings | None = None,
    reuse: Baseline | None = None,
    use_ground_truth: bool = False,
    surge_mps: tuple[float, float] | None = None,
    thrust_n_per_unit: float | None = None,
) -> ResimResult:
    """Re-simulate ``log`` in closed loop: the recorded config (baseline), then the what-if.

    ``overrides`` (``{"pid.kp": 0.8}``, the keys of replay's ``--set``) and ``config`` (replacing
    the recorded config) make the what-if; both runs share the world and the noise streams of
    ``seed`` (default: the recorded scenario's), so the setting is their only difference.
    ``world``: "scenario" (the recorded scenario, exactly), "log" (reconstructed from the
    log's data with an identified yaw model) or "auto" (the first when there is one).
    ``ensemble=N`` adds N pairs of runs (baseline and what-if) with fresh noise seeds (and,
    for a reconstructed world, yaw parameters drawn from their confidence region): the band
    of the what-if and of its estimate (recorded + what-if - baseline). ``settings``: how every run
    is scored (``score_run``'s). ``reuse``: the ``Baseline.of`` an earlier result for the same
    log, world, seed and settings (a sweep simulates the baseline once). A reconstructed world
    never reads ground truth (``/sim/*``) unless ``use_ground_truth``; ``surge_mps`` (lo, hi) states
    the surge speed the log cannot tell; ``thrust_n_per_unit`` a linear thrust curve for normalised
    thruster commands. Raises ``UnusableLogError`` naming what the log lacks (or why its vehicle
    cannot be identified).
    """
    name = log_name(log)
    if ensemble < 0:
        raise ResimError(f"{name}: ensemble must be >= 0, got {ensemble}")
    options = {"use_ground_truth": use_ground_truth, "surge_mps": surge_mps, "thrust_n_per_unit": thrust_n_per_unit}
    b = reuse if reuse is not None else baseline_of(log, world, seed, settings, name, **options)
    what_cfg = whatif_config(b.config, config, overrides, name)
    if what_cfg == b.config:
        whatif = replace(b.baseline, label="whatif")  # the same config in the same world: the same run
    else:
        whatif = simulated_run("whatif", b.scenario, what_cfg, settings, name)
    seeds = ensemble_seeds(b.scenario.seed, ensemble)
    band, bases = run_ensemble(b.world, b.scenario, seeds, (b.config, what_cfg), settings, name)
    ends = surge_ends(b, what_cfg, settings, name)
    return ResimResult(
        name,
        dict(overrides or {}),
        b.scenario.seed,
        b.world,
        b.recorded,
        b.baseline,
        whatif,
        swing_credibility(b, whatif, ends),
        tuple(band),
        seeds,
        tuple(bases),
        ends,
        b.credibility,
        b.ends,
    )
