"""Evaluation windows: which heading samples the Table 6 figures are taken over.

Rules (all times are ``t_s``, seconds from the log's start):

* ``arrival`` (default): from the first compass sample whose deviation is
  within ``band_deg`` (2 deg) of the target active at that instant, to the end
  of the run. A run that never comes within the band has an empty window: its
  Table 6 figures are None and it fails.
* ``whole``: every sample.
* ``from``: samples with ``t_s >= start_s`` (the paper reads its Table 6 after
  about 20 s).
* ``interval``: samples with ``start_s <= t_s <= end_s``.

The first arrival is taken once per run, not again after a target change.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import SettingsError

KINDS = ("arrival", "whole", "from", "interval")


@dataclass(frozen=True)
class Window:
    """An evaluation window rule (see the module docstring)."""

    kind: str = "arrival"
    start_s: float | None = None
    end_s: float | None = None
    band_deg: float = 2.0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise SettingsError("window", f"unknown kind {self.kind!r} (one of {', '.join(KINDS)})")
        if not (math.isfinite(self.band_deg) and self.band_deg > 0):
            raise SettingsError("window.band_deg", f"must be a positive number, got {self.band_deg!r}")
        if self.kind in ("from", "interval") and (self.start_s is None or not math.isfinite(self.start_s)):
            raise SettingsError("window.start_s", f"a {self.kind!r} window needs a finite start time")
        if self.kind == "interval":
            start, end = self.start_s, self.end_s
            if start is None or end is None or not math.isfinite(end) or end < start:
                raise SettingsError("window.end_s", f"an interval needs a finite end >= start, got {self.end_s!r}")

    @classmethod
    def arrival(cls, band_deg: float = 2.0) -> Window:
        """From the first arrival within ``band_deg`` to the end (the default)."""
        return cls("arrival", band_deg=band_deg)

    @classmethod
    def whole(cls) -> Window:
        """The whole run."""
        return cls("whole")

    @classmethod
    def from_time(cls, start_s: float) -> Window:
        """From ``start_s`` seconds after the log's start to the end."""
        return cls("from", start_s=float(start_s))

    @classmethod
    def interval(cls, start_s: float, end_s: float) -> Window:
        """An explicit interval ``[start_s, end_s]``."""
        return cls("interval", start_s=float(start_s), end_s=float(end_s))

    @classmethod
    def parse(cls, text: str) -> Window:
        """Parse the command-line form: ``arrival``, ``arrival:1.5``, ``whole``,
        ``from:20`` or ``interval:20:60``."""
        parts = text.strip().split(":")
        try:
            if parts[0] == "arrival" and len(parts) <= 2:
                return cls.arrival(float(parts[1])) if len(parts) == 2 else cls.arrival()
            if parts[0] == "whole" and len(parts) == 1:
                return cls.whole()
            if parts[0] == "from" and len(parts) == 2:
                return cls.from_time(float(parts[1]))
            if parts[0] == "interval" and len(parts) == 3:
                return cls.interval(float(parts[1]), float(parts[2]))
        except ValueError as err:
            if isinstance(err, SettingsError):
                raise
            raise SettingsError("window", f"cannot read {text!r}: {err}") from err
        raise SettingsError("window", f"cannot read {text!r} (arrival[:BAND], whole, from:T, interval:T0:T1)")

    @classmethod
    def from_dict(cls, data: Any) -> Window:
        """Build from a campaign.toml ``[window]`` table."""
        if not isinstance(data, dict):
            raise SettingsError("window", f"expected a table, got {type(data).__name__}")
        known = {"kind", "start_s", "end_s", "band_deg"}
        for key in data:
            if key not in known:
                raise SettingsError(f"window.{key}", "unknown key")
        try:
            return cls(**data)
        except TypeError as err:
            raise SettingsError("window", str(err)) from err

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (part of the scoring config hash)."""
        return {"kind": self.kind, "start_s": self.start_s, "end_s": self.end_s, "band_deg": self.band_deg}

    def describe(self) -> str:
        """A short human form, e.g. ``from first arrival within 2 deg``."""
        if self.kind == "arrival":
            return f"from first arrival within {self.band_deg:g} deg"
        if self.kind == "whole":
            return "whole run"
        if self.kind == "from":
            return f"from t = {self.start_s:g} s"
        return f"t = {self.start_s:g} .. {self.end_s:g} s"

    def mask(self, t_s: np.ndarray, deviation_deg: np.ndarray) -> tuple[np.ndarray, float | None, float | None]:
        """Boolean mask of the samples in the window, and its first and last sample times.

        The times are None when the window holds no sample.
        """
        t_s = np.asarray(t_s, dtype=float)
        if self.kind == "whole":
            mask = np.ones(t_s.shape, dtype=bool)
        elif self.kind == "from":
            mask = t_s >= self.start_s
        elif self.kind == "interval":
            mask = (t_s >= self.start_s) & (t_s <= self.end_s)
        else:
            inside = np.flatnonzero(np.abs(np.asarray(deviation_deg, dtype=float)) <= self.band_deg)
            mask = np.zeros(t_s.shape, dtype=bool)
            if inside.size:
                mask[inside[0] :] = True
        if not mask.any():
            return mask, None, None
        sel = t_s[mask]
        return mask, float(sel[0]), float(sel[-1])


def window_lines(windows: Mapping[str, str]) -> tuple[str, list[str]]:
    """The evaluation window in words: one phrase when every run has the same one, else per run.

    ``windows`` maps a run (its key) to its window's description. Returns the
    header's phrase and, when the runs' windows differ, one line per window
    naming its runs, the most common first (e.g. a campaign.toml's ``from:20`` beside the default).
    """
    groups: dict[str, list[str]] = {}
    for key, desc in sorted(windows.items()):
        groups.setdefault(desc, []).append(key)
    if len(groups) <= 1:
        return next(iter(groups), "no run"), []
    groups = dict(sorted(groups.items(), key=lambda dk: -len(dk[1])))  # the most common window first
    phrase = "windows differ by run: " + ", ".join(
        f"{d} ({len(k)} run{'' if len(k) == 1 else 's'})" for d, k in groups.items()
    )
    return phrase, [f"  window {d}: {', '.join(k)}" for d, k in groups.items()]
