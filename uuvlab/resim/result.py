"""ResimResult: what a re-simulation found, as data (rendering lives elsewhere)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import pandas as pd

from uuvlab.logs.contract import Record
from uuvlab.logs.model import MissionLog
from uuvlab.metrics.score import RunScore
from uuvlab.onboard import ControllerConfig
from uuvlab.sim.runner import SimRun

from .credibility import TABLE6_FIGURES, Credibility
from .world import World

#: The Table 6 row of a run: the three figures and the verdict.
TABLE6_KEYS: tuple[str, ...] = (*TABLE6_FIGURES, "passed")

#: The share of a what-if's effect a reconstructed world may get wrong (its sensitivity to the setting,
#: not its level): calibrated by bench/resim_calibration.py (paper-case-2 rebuilt without ground truth
#: in full dynamics under-states kp=0.35's effect on the std by a sixth), docs/resim.md.
REL_MODEL_ERROR = 0.25

#: The runs of a result, in the order they are shown.
RUNS: tuple[str, ...] = ("recorded", "baseline", "whatif")


@dataclass(frozen=True, eq=False)
class ResimRun:
    """One run of a re-simulation: the log (recorded or simulated), its score, its config.

    ``run`` is a simulated run (its ``records`` are what ``--out`` writes); None for the recording.
    """

    label: str
    log: MissionLog = field(repr=False)
    score: RunScore = field(repr=False)
    config: ControllerConfig | None = field(repr=False)
    run: SimRun | None = field(default=None, repr=False)

    @property
    def records(self) -> tuple[Record, ...] | None:
        """A simulated run's records (built from its columns when first asked for); None for the recording."""
        return None if self.run is None else self.run.records

    @property
    def table6(self) -> dict[str, Any]:
        """``{max_abs_deviation_deg, mean_deviation_deg, std_deviation_deg, passed}``."""
        return {k: self.score.figures[k] for k in TABLE6_KEYS}

    def series(self) -> dict[str, pd.DataFrame]:
        """The run's series: ``heading`` (t_s, heading_deg, target_deg, deviation_deg), ``alpha3``
        and ``lateral`` (t_s and the plan's alpha3_deg / lateral_offset_m), ``thrusts`` (t_s, t1_n..t4_n)."""
        dev = self.score.deviation
        plan, thr = self.log.plan, self.log.thrusters
        return {
            "heading": dev[["t_s", "heading_deg", "target_deg", "deviation_deg"]].reset_index(drop=True),
            "alpha3": plan[["t_s", "alpha3_deg"]].reset_index(drop=True),
            "lateral": plan[["t_s", "lateral_offset_m"]].reset_index(drop=True),
            "thrusts": thr[["t_s", "t1_n", "t2_n", "t3_n", "t4_n"]].reset_index(drop=True),
        }


def _num(value: Any) -> float:
    """A figure as a float: NaN for a figure a run does not have (None: its window is empty)."""
    return math.nan if value is None else float(value)


def _plain_row(row: dict[str, Any]) -> dict[str, Any]:
    return {k: _plain(v) for k, v in row.items()}


def _plain(value: Any) -> Any:
    """A figure for JSON: NaN as None, numpy scalars as Python values."""
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


@dataclass(frozen=True, eq=False)
class ResimResult:
    """Recorded, baseline and what-if runs, their scores, the world, the credibility, the ensemble.

    ``ensemble`` holds the Table 6 of each ensemble run (what-if setting, parameters drawn
    from the model's confidence region when there is one, fresh noise seeds); ``band`` their
    range, the main what-if included.
    """

    log_path: str
    overrides: dict[str, Any]
    seed: int
    world: World
    recorded: ResimRun
    baseline: ResimRun
    whatif: ResimRun
    credibility: Credibility
    ensemble: tuple[dict[str, Any], ...] = ()
    ensemble_seeds: tuple[int, ...] = ()
    ensemble_baselines: tuple[dict[str, Any], ...] = ()
    #: the what-if at each end of the surge prior (``api.surge_ends``): surge_mps, baseline, whatif Table 6
    ends: tuple[dict[str, Any], ...] = ()
    #: the credibility of the baseline alone (before the what-if's swing over the prior); None: ``credibility``
    baseline_credibility: Credibility | None = None
    #: the baseline runs at the prior's ends (``api.Baseline.ends``), for a sweep to reuse
    baseline_ends: tuple[Any, ...] = ()

    @property
    def base_credibility(self) -> Credibility:
        """The baseline's credibility, shared by every what-if of the log (a sweep reuses it)."""
        return self.baseline_credibility or self.credibility

    @property
    def model(self) -> Any:
        """The identified yaw model (world="log"), or None."""
        return self.world.model

    def run(self, label: str) -> ResimRun:
        """``"recorded"``, ``"baseline"`` or ``"whatif"``."""
        if label not in RUNS:
            raise KeyError(label)
        run: ResimRun = getattr(self, label)
        return run

    @property
    def world_error(self) -> dict[str, float]:
        """Per Table 6 figure, how far the world's baseline lands from the recording: 0 in an EXACT
        world; in a reconstructed one, the world's own error where it can be measured."""
        rec, base = self.recorded.table6, self.baseline.table6
        exact = self.credibility.verdict == "EXACT"
        return {k: 0.0 if exact else abs(_num(base[k]) - _num(rec[k])) for k in TABLE6_FIGURES}

    @property
    def band_floor(self) -> dict[str, float]:
        """Per figure, the half-width added to every band in a reconstructed world (0 when EXACT): the world
        error, never less than a tenth of the baseline's heading RMS against the recording (a noise-free
        run's ensemble spans 1e-3 deg, far less than the reconstruction's own error), plus
        ``REL_MODEL_ERROR`` of the effect (a world that is off moves the effect in proportion)."""
        if self.credibility.verdict == "EXACT":
            return dict.fromkeys(TABLE6_FIGURES, 0.0)
        rms = self.credibility.heading_rms_deg
        least = 0.1 * rms if math.isfinite(rms) else 0.0
        effect = self.effect
        return {
            k: max(v, least, 1e-3) + REL_MODEL_ERROR * abs(effect[k]) if math.isfinite(v + effect[k]) else math.inf
            for k, v in self.world_error.items()
        }

    def _widened(self, values: dict[str, list[float]]) -> dict[str, tuple[float, float]]:
        """(min - world error, max + world error) per figure: the ensemble's spread (drawn
        parameters, fresh noise) does not hold what the reconstruction gets wrong (start pose,
        axis, tunnel width), so the band carries that error as the baseline measured it."""
        err = self.band_floor
        return {k: (min(v) - err[k], max(v) + err[k]) for k, v in values.items()}

    @property
    def band(self) -> dict[str, tuple[float, float]]:
        """Per Table 6 figure, (min, max) over the what-if and the ensemble runs, widened by
        ``world_error``; empty without an ensemble."""
        if not self.ensemble and not self.ends:
            return {}
        rows = [self.whatif.table6, *self.ensemble, *(e["whatif"] for e in self.ends)]
        return self._widened({k: [_num(r[k]) for r in rows] for k in TABLE6_FIGURES})

    @property
    def estimate(self) -> dict[str, float]:
        """The what-if's Table 6 as the recording would have changed: recorded + (what-if - baseline).

        In an EXACT world the baseline is the recording and this is the what-if itself; in a
        reconstructed one it carries over only the change the setting makes, so that what the
        world gets wrong about the run (a bias it does not model) cancels out.
        """
        rec, base, what = self.recorded.table6, self.baseline.table6, self.whatif.table6
        if self.credibility.verdict == "EXACT":
            return {k: _num(what[k]) for k in TABLE6_FIGURES}
        return {k: _num(rec[k]) + (_num(what[k]) - _num(base[k])) for k in TABLE6_FIGURES}

    @property
    def estimate_passed(self) -> bool:
        """The estimate row's own verdict: its figures against the recording's thresholds (not the
        what-if's verdict, which judges another run's figures)."""
        rec = self.recorded.score
        figures = {**rec.figures, **self.estimate}
        return not rec.settings.thresholds.failures(figures)

    @property
    def effect(self) -> dict[str, float]:
        """Per Table 6 figure, what the setting changes: what-if - baseline (same world, same noise)."""
        base, what = self.baseline.table6, self.whatif.table6
        return {k: _num(what[k]) - _num(base[k]) for k in TABLE6_FIGURES}

    def _pairs(self) -> list[tuple[dict[str, Any], dict[str, Any]]]:
        """(what-if, baseline) Table 6 of every pair: the main one, the ensemble's, the prior's ends."""
        pairs = [(self.whatif.table6, self.baseline.table6)]
        if len(self.ensemble_baselines) == len(self.ensemble):
            pairs += list(zip(self.ensemble, self.ensemble_baselines, strict=True))
        return pairs + [(e["whatif"], e["baseline"]) for e in self.ends]

    @property
    def effect_band(self) -> dict[str, tuple[float, float]]:
        """Per figure, (min, max) of the effect over every pair (``_pairs``), widened by ``band_floor``;
        the main effect alone, widened, without an ensemble or a prior's ends."""
        values = {k: [_num(w[k]) - _num(b[k]) for w, b in self._pairs()] for k in TABLE6_FIGURES}
        return self._widened(values)

    @property
    def distinguishable(self) -> dict[str, bool]:
        """Per figure, True when the effect's band excludes zero: the setting changes that figure for sure."""
        return {k: bool(lo > 0 or hi < 0) for k, (lo, hi) in self.effect_band.items()}

    @property
    def estimate_band(self) -> dict[str, tuple[float, float]]:
        """Per Table 6 figure, (min, max) of ``estimate`` over the what-if and each ensemble pair
        (its own what-if minus its own baseline, in its drawn world), widened by ``world_error``;
        empty without an ensemble."""
        if (not self.ensemble and not self.ends) or len(self.ensemble_baselines) != len(self.ensemble):
            return {}
        rec = self.recorded.table6
        values = {k: [_num(rec[k]) + (_num(w[k]) - _num(b[k])) for w, b in self._pairs()] for k in TABLE6_FIGURES}
        return self._widened(values)

    def table6(self) -> dict[str, dict[str, Any]]:
        """The three Table 6 rows."""
        return {label: {k: _plain(v) for k, v in self.run(label).table6.items()} for label in RUNS}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``world``, ``credibility``, ``model``, ``table6``, the figures, the ensemble."""
        model = self.model
        return {
            "log": self.log_path,
            "overrides": dict(self.overrides),
            "seed": self.seed,
            "world": self.world.to_dict(),
            "credibility": self.credibility.to_dict(),
            "model": None if model is None else model.to_dict(),
            "table6": self.table6(),
            "figures": {label: {k: _plain(v) for k, v in self.run(label).score.figures.items()} for label in RUNS},
            "ensemble": {
                "runs": len(self.ensemble),
                "seeds": list(self.ensemble_seeds),
                "table6": [{k: _plain(v) for k, v in r.items()} for r in self.ensemble],
                "band": {k: list(v) for k, v in self.band.items()},
                "world_error": self.world_error,
                "baselines_table6": [{k: _plain(v) for k, v in r.items()} for r in self.ensemble_baselines],
            },
            "estimate": {
                "table6": self.estimate,
                "passed": self.estimate_passed,
                "band": {k: list(v) for k, v in self.estimate_band.items()},
            },
            "effect": {
                "whatif_minus_baseline": self.effect,
                "band": {k: list(v) for k, v in self.effect_band.items()},
                "distinguishable": self.distinguishable,
            },
            "surge_ends": [
                {"surge_mps": e["surge_mps"], "baseline": _plain_row(e["baseline"]), "whatif": _plain_row(e["whatif"])}
                for e in self.ends
            ],
        }

    def to_pandas(self) -> pd.DataFrame:
        """Every score figure, one row per run (recorded, baseline, whatif, then ensemble-1...)."""
        rows = [{"run": label, **self.run(label).score.figures} for label in RUNS]
        rows += [{"run": f"ensemble-{i + 1}", **r} for i, r in enumerate(self.ensemble)]
        return pd.DataFrame(rows)
