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

The first arrival is taken once per run, not again after a target change. Only readings
with a heading controller engaged (``engaged.engagement``) are in a window, whatever its rule.

What a window must hold (H8 of issue 26: one reading gave a "PASS" with std 0): at least
``MIN_WINDOW_SAMPLES`` (10) readings over at least ``MIN_WINDOW_DURATION_S`` (1 s) of engaged
time (the sum of the intervals between consecutive readings that are both in the window, gaps
not counted). Ten readings are one second at the paper's 10 Hz compass, the least over which a
standard deviation says anything about holding a heading (its relative standard error is
about 1 / sqrt(2 (n - 1)): 24 % at 10 readings, 71 % at 2); a shorter window is not evaluated.
``ScoreSettings.min_window_samples`` / ``min_window_duration_s`` change the minimum.

A tracking reference (``is_tracking``: the target moves by ``TRACKING_STEP_DEG`` or more
between more than half of the consecutive readings, e.g. a helix or a circle) has no "arrival"
to wait for: there the ``arrival`` rule takes the whole run (``effective_window``), and says so.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import SettingsError

KINDS = ("arrival", "whole", "from", "interval")
#: The least a window must hold to be evaluated (see the module docstring).
MIN_WINDOW_SAMPLES = 10
MIN_WINDOW_DURATION_S = 1.0
#: A target that moves by this much between most consecutive readings is a tracking reference; an
#: ArduSub heading-hold target wanders by hundredths of a degree, a helix moves by tenths.
TRACKING_STEP_DEG = 0.05
TRACKING_SHARE = 0.5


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


def is_tracking(target_deg: np.ndarray) -> bool:
    """True when the target changes continuously (a tracking reference, see the module docstring)."""
    target = np.asarray(target_deg, dtype=float)
    if target.size < MIN_WINDOW_SAMPLES:
        return False
    step = np.abs((np.diff(target) + 180.0) % 360.0 - 180.0)  # wrapped: a circle crosses north
    return bool((step >= TRACKING_STEP_DEG).mean() > TRACKING_SHARE)


def effective_window(window: Window, target_deg: np.ndarray) -> tuple[Window, str | None]:
    """The window to score with and a note when it is not the one asked for: ``arrival`` on a tracking
    reference is the whole run (a moving target has no arrival to wait for)."""
    if window.kind == "arrival" and is_tracking(target_deg):
        note = (
            "the target changes at nearly every reading (a tracking reference): the window is the whole log "
            "(--window from:T or interval:T0:T1 chooses another)"
        )
        return Window.whole(), note
    return window, None


def observed_s(t_s: np.ndarray, mask: np.ndarray, is_gap: np.ndarray) -> tuple[np.ndarray, float]:
    """The intervals between consecutive readings both in ``mask`` and not a gap, and their total (s)."""
    if t_s.size < 2:
        return np.zeros(0, dtype=bool), 0.0
    pair = mask[:-1] & mask[1:] & ~is_gap
    return pair, float(np.diff(t_s)[pair].sum())


def too_short(
    samples: int,
    duration_s: float,
    min_samples: int = MIN_WINDOW_SAMPLES,
    min_duration_s: float = MIN_WINDOW_DURATION_S,
) -> str | None:
    """Why a window of ``samples`` readings over ``duration_s`` is too short to evaluate, or None."""
    if samples >= min_samples and duration_s >= min_duration_s:
        return None
    return (
        f"the window holds {samples} reading{'' if samples == 1 else 's'} over {duration_s:.3g} s: Table 6 needs "
        f"at least {min_samples} readings over {min_duration_s:g} s (a longer window, e.g. --window whole)"
    )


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
