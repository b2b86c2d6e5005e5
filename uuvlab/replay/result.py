"""ReplayResult: what a replay found, as data (rendering lives elsewhere)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import pandas as pd

from uuvlab.onboard import ControllerConfig

from .comparison import Divergence, ReplayVerdict, SignalComparison


@dataclass(frozen=True, eq=False)
class ReplayResult:
    """The re-run outputs, the recorded ones, and their comparison per signal."""

    log_path: str
    verdict: ReplayVerdict
    order: str
    links_used: int
    order_differences: int
    events: int
    config: ControllerConfig
    config_source: str
    recorded_config: ControllerConfig | None
    signals: tuple[SignalComparison, ...]
    unmatched: dict[str, tuple[int, int]]
    first_divergence: Divergence | None
    plan: pd.DataFrame = field(repr=False)
    control: pd.DataFrame = field(repr=False)
    thrusters: pd.DataFrame = field(repr=False)
    aligned: dict[str, pd.DataFrame] = field(repr=False)

    @property
    def ok(self) -> bool:
        """True for IDENTICAL and WITHIN_TOLERANCE."""
        return self.verdict in (ReplayVerdict.IDENTICAL, ReplayVerdict.WITHIN_TOLERANCE)

    def signal(self, name: str) -> SignalComparison:
        """The comparison of ``table.signal``."""
        for s in self.signals:
            if s.name == name:
                return s
        raise KeyError(name)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the verdict under ``"verdict"``)."""
        return {
            "log": self.log_path,
            "verdict": self.verdict,
            "order": self.order,
            "links_used": self.links_used,
            "order_differences": self.order_differences,
            "events": self.events,
            "config_source": self.config_source,
            "config": self.config.to_dict(),
            "recorded_config": None if self.recorded_config is None else self.recorded_config.to_dict(),
            "unmatched": {k: {"recorded_only": a, "rerun_only": b} for k, (a, b) in self.unmatched.items()},
            "first_divergence": None if self.first_divergence is None else vars(self.first_divergence).copy(),
            "signals": [s.to_dict() for s in self.signals],
        }

    def to_pandas(self) -> pd.DataFrame:
        """The per-signal comparison table, one row per signal."""
        rows = []
        for s in self.signals:
            d = s.first_divergence
            rows.append(
                {
                    "signal": s.name,
                    "matched": s.matched,
                    "identical": s.identical,
                    "within_tolerance": s.within_tolerance,
                    "max_abs_diff": s.max_abs_diff,
                    "rms_diff": s.rms_diff,
                    "tolerance": s.tolerance,
                    "first_divergence_t_s": None if d is None else d.t_s,
                    "first_divergence_input": None if d is None else d.input,
                }
            )
        return pd.DataFrame(rows)
