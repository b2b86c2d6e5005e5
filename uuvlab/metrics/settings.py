"""What decides a score besides the log: the pass/fail ``Thresholds`` and the whole
``ScoreSettings`` (window, thresholds, bands, replay), whose hash keys the campaign store."""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from .errors import SettingsError
from .windows import MIN_WINDOW_DURATION_S, MIN_WINDOW_SAMPLES, TRACKING_SHARE, TRACKING_STEP_DEG, Window

#: The vehicle's thrust watchdog (``uuvlab live-test --command-timeout``, default 0.5 s): a node silent
#: longer than this no longer controls the heading, so its readings are not scored (``engaged``).
COMMAND_TIMEOUT_S = 0.5
#: The fixed rules of what is evaluated (``engaged``, ``windows``): part of the config hash, so runs
#: stored before these rules (a MANUAL log stored as a PASS) are scored again, not skipped.
EVALUATION_RULES: dict[str, float] = {
    "command_timeout_s": COMMAND_TIMEOUT_S,
    "tracking_step_deg": TRACKING_STEP_DEG,
    "tracking_share": TRACKING_SHARE,
}


def _failure_value(value: float | None) -> str:
    # Not format.fmt_value: failure sentences are stored in the campaign database, and
    # their wording ("none", three decimals) is what existing rows say.
    return "none" if value is None else f"{value:.3f}"


@dataclass(frozen=True)
class Thresholds:
    """Pass/fail limits; None switches a check off. Default: the paper's std <= 3 deg."""

    max_std_deviation_deg: float | None = 3.0
    max_abs_deviation_deg: float | None = None
    max_abs_mean_deviation_deg: float | None = None
    max_settling_time_s: float | None = None
    min_within_5deg_share: float | None = None
    max_lateral_abs_m: float | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise SettingsError(f"thresholds.{f.name}", f"must be a number >= 0 or absent, got {value!r}")
            # Frozen dataclass: an int limit from TOML is stored as the float it stands for.
            object.__setattr__(self, f.name, float(value))

    @classmethod
    def from_dict(cls, data: Any) -> Thresholds:
        """Build from a campaign.toml ``[thresholds]`` table; unknown keys are errors."""
        if not isinstance(data, Mapping):
            raise SettingsError("thresholds", f"expected a table, got {type(data).__name__}")
        known = {f.name for f in fields(cls)}
        for key in data:
            if key not in known:
                raise SettingsError(f"thresholds.{key}", f"unknown key (known: {', '.join(sorted(known))})")
        return cls(**dict(data))

    def to_dict(self) -> dict[str, float | None]:
        """JSON-ready form (part of the scoring config hash)."""
        return asdict(self)

    def failures(self, figures: Mapping[str, Any]) -> list[str]:
        """The checks the figures fail, as readable sentences (empty: passed)."""
        out: list[str] = []
        if figures.get("window_samples", 0) == 0:
            return [
                "evaluation window is empty: the heading never came within the band of the target "
                "(--window whole scores every reading)"
            ]

        def over(limit: float | None, value: float | None, text: str) -> None:
            if limit is None:
                return
            if value is None or not math.isfinite(value) or value > limit:
                out.append(f"{text} {_failure_value(value)} > {limit:g}")

        over(self.max_std_deviation_deg, figures.get("std_deviation_deg"), "std deviation (deg)")
        over(self.max_abs_deviation_deg, figures.get("max_abs_deviation_deg"), "max |deviation| (deg)")
        mean = figures.get("mean_deviation_deg")
        over(self.max_abs_mean_deviation_deg, None if mean is None else abs(mean), "|mean deviation| (deg)")
        over(self.max_settling_time_s, figures.get("settling_time_s"), "settling time (s)")
        over(self.max_lateral_abs_m, figures.get("lateral_max_abs_m"), "max |lateral offset| (m)")
        share = figures.get("within_5deg_share")
        if self.min_within_5deg_share is not None and (share is None or share < self.min_within_5deg_share):
            out.append(f"share within 5 deg {_failure_value(share)} < {self.min_within_5deg_share:g}")
        return out


@dataclass(frozen=True)
class ScoreSettings:
    """Everything besides the log that decides a score; its hash keys the campaign store."""

    window: Window = field(default_factory=Window)
    thresholds: Thresholds = field(default_factory=Thresholds)
    settle_band_deg: float = 5.0
    lateral_band_m: float = 0.1
    gap_factor: float = 3.0
    replay: bool = False
    replay_overrides: tuple[tuple[str, Any], ...] = ()
    #: the least a window must hold to be evaluated (``windows``: 10 readings over 1 s)
    min_window_samples: int = MIN_WINDOW_SAMPLES
    min_window_duration_s: float = MIN_WINDOW_DURATION_S

    def __post_init__(self) -> None:
        n, d = self.min_window_samples, self.min_window_duration_s
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise SettingsError("min_window_samples", f"must be a whole number >= 1, got {n!r}")
        if isinstance(d, bool) or not isinstance(d, (int, float)) or not math.isfinite(d) or d < 0:
            raise SettingsError("min_window_duration_s", f"must be a number of seconds >= 0, got {d!r}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, canonical form."""
        return {
            "window": self.window.to_dict(),
            "thresholds": self.thresholds.to_dict(),
            "settle_band_deg": self.settle_band_deg,
            "lateral_band_m": self.lateral_band_m,
            "gap_factor": self.gap_factor,
            "replay": self.replay,
            "replay_overrides": [list(kv) for kv in self.replay_overrides],
            "min_window_samples": self.min_window_samples,
            "min_window_duration_s": self.min_window_duration_s,
            "evaluation": dict(EVALUATION_RULES),
        }

    def config_hash(self) -> str:
        """sha256 (hex, first 16 digits) of the canonical JSON of the settings."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]
