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
        return {k: 0.0 if exact else abs(float(base[k]) - float(rec[k])) for k in TABLE6_FIGURES}

    def _widened(self, values: dict[str, list[float]]) -> dict[str, tuple[float, float]]:
        """(min - world error, max + world error) per figure: the ensemble's spread (drawn
        parameters, fresh noise) does not hold what the reconstruction gets wrong (start pose,
        axis, tunnel width), so the band carries that error as the baseline measured it."""
        err = self.world_error
        return {k: (min(v) - err[k], max(v) + err[k]) for k, v in values.items()}

    @property
    def band(self) -> dict[str, tuple[float, float]]:
        """Per Table 6 figure, (min, max) over the what-if and the ensemble runs, widened by
        ``world_error``; empty without an ensemble."""
        if not self.ensemble:
            return {}
        rows = [self.whatif.table6, *self.ensemble]
        return self._widened({k: [float(r[k]) for r in rows] for k in TABLE6_FIGURES})

    @property
    def estimate(self) -> dict[str, float]:
        """The what-if's Table 6 as the recording would have changed: recorded + (what-if - baseline).

        In an EXACT world the baseline is the recording and this is the what-if itself; in a
        reconstructed one it carries over only the change the setting makes, so that what the
        world gets wrong about the run (a bias it does not model) cancels out.
        """
        rec, base, what = self.recorded.table6, self.baseline.table6, self.whatif.table6
        if self.credibility.verdict == "EXACT":
            return {k: float(what[k]) for k in TABLE6_FIGURES}
        return {k: float(rec[k]) + (float(what[k]) - float(base[k])) for k in TABLE6_FIGURES}

    @property
    def estimate_band(self) -> dict[str, tuple[float, float]]:
        """Per Table 6 figure, (min, max) of ``estimate`` over the what-if and each ensemble pair
        (its own what-if minus its own baseline, in its drawn world), widened by ``world_error``;
        empty without an ensemble."""
        if not self.ensemble or len(self.ensemble_baselines) != len(self.ensemble):
            return {}
        rec = self.recorded.table6
        values = {
            k: [self.estimate[k]]
            + [float(rec[k]) + (float(w[k]) - float(b[k])) for w, b in zip(self.ensemble, self.ensemble_baselines)]
            for k in TABLE6_FIGURES
        }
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
            "estimate": {"table6": self.estimate, "band": {k: list(v) for k, v in self.estimate_band.items()}},
        }

    def to_pandas(self) -> pd.DataFrame:
        """Every score figure, one row per run (recorded, baseline, whatif, then ensemble-1...)."""
        rows = [{"run": label, **self.run(label).score.figures} for label in RUNS]
        rows += [{"run": f"ensemble-{i + 1}", **r} for i, r in enumerate(self.ensemble)]
        return pd.DataFrame(rows)
