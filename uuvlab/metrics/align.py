"""Alignment of runs on one axis, so that several runs can be overlaid.

``align_runs(logs, Alignment(mode)) -> AlignedRuns``: for each run an axis
(``RunAxis``) that maps its log times ``t_s`` to the common x. The modes:

* ``time``: log time from the start (x = t_s).
* ``arrival``: time since the first compass reading within ``band_deg`` (2 deg)
  of the target (the start of the default evaluation window, DESIGN 7):
  x = t_s - t_arrival.
* ``station``: distance along the tunnel's centreline (``station_m`` of the
  ground truth, interpolated at t_s; NaN outside the ground truth's span).
  Only simulated runs (or re-simulations) have it.
* ``event``: time since a mission event (``events.mission_events``): the
  ``event_index``-th event of ``event_kind`` (default: the first target change,
  which is where a bend begins).

A run that cannot be aligned as asked (no ground truth, never within the band,
no such event) keeps ``ok`` False and says why in ``reason``; it is not dropped.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from .deviation import heading_deviation
from .errors import MetricsError, SettingsError
from .events import KINDS, EventSet, mission_events
from .windows import Window

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog

MODES = ("time", "arrival", "station", "event")
#: Columns of ``AlignedRuns.to_pandas()``.
AXIS_COLUMNS = ("path", "mode", "aligned", "origin_s", "reason")


@dataclass(frozen=True)
class Alignment:
    """How runs are aligned (see the module docstring)."""

    mode: str = "time"
    band_deg: float = 2.0
    event_kind: str = "target"
    event_index: int = 0

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise SettingsError("alignment", f"unknown mode {self.mode!r} (one of {', '.join(MODES)})")
        if self.event_kind not in KINDS:
            raise SettingsError("alignment.event_kind", f"unknown event kind {self.event_kind!r}")
        if not (np.isfinite(self.band_deg) and self.band_deg > 0):
            raise SettingsError("alignment.band_deg", f"must be a positive number, got {self.band_deg!r}")
        if self.event_index < 0:
            raise SettingsError("alignment.event_index", f"must be >= 0, got {self.event_index}")

    @property
    def x_title(self) -> str:
        """The common axis's title, with its unit."""
        if self.mode == "time":
            return "time from start (s)"
        if self.mode == "arrival":
            return f"time since arrival within {self.band_deg:g} deg (s)"
        if self.mode == "station":
            return "distance along the tunnel (m)"
        return f"time since {self._event_words()} (s)"

    def _event_words(self) -> str:
        nth = "first" if self.event_index == 0 else f"event {self.event_index + 1} of kind"
        return f"{nth} {self.event_kind} event" if self.event_kind != "target" else f"{nth} target change"

    def describe(self) -> str:
        """A short human form, e.g. ``aligned by time since arrival within 2 deg``."""
        return "aligned by " + self.x_title.rsplit(" (", 1)[0]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "mode": self.mode,
            "band_deg": self.band_deg,
            "event_kind": self.event_kind,
            "event_index": self.event_index,
        }


@dataclass(frozen=True, eq=False)
class RunAxis:
    """One run's map from log time to the common x: ``x = t_s - origin_s`` or its station."""

    path: str
    mode: str
    origin_s: float | None
    reason: str = ""
    station_t_s: np.ndarray | None = field(default=None, repr=False)
    station_m: np.ndarray | None = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        """True when the run could be aligned as asked."""
        return not self.reason

    def x(self, t_s: Any) -> np.ndarray:
        """The common x of log times ``t_s`` (all NaN for a run that could not be aligned)."""
        t = np.asarray(t_s, dtype=float)
        if not self.ok:
            return np.full(t.shape, np.nan)
        if self.mode == "station":
            assert self.station_t_s is not None and self.station_m is not None  # set whenever ok
            station: np.ndarray = np.interp(t, self.station_t_s, self.station_m, left=np.nan, right=np.nan)
            return station
        shifted: np.ndarray = t - float(self.origin_s or 0.0)
        return shifted

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the columns of ``AXIS_COLUMNS``."""
        return {
            "path": self.path,
            "mode": self.mode,
            "aligned": self.ok,
            "origin_s": self.origin_s,
            "reason": self.reason,
        }


@dataclass(frozen=True, eq=False)
class AlignedRuns:
    """The axes of several runs under one ``Alignment``, in the order given."""

    alignment: Alignment
    runs: tuple[RunAxis, ...]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the alignment and one entry per run."""
        return {"alignment": self.alignment.to_dict(), "runs": [r.to_dict() for r in self.runs]}

    def to_pandas(self) -> pd.DataFrame:
        """One row per run, the columns of ``AXIS_COLUMNS``."""
        return pd.DataFrame([r.to_dict() for r in self.runs], columns=list(AXIS_COLUMNS))


def arrival_time(log: MissionLog, band_deg: float = 2.0) -> float | None:
    """The first compass reading's t_s within ``band_deg`` of the target, or None (never)."""
    frame = heading_deviation(log).frame
    _, start, _ = Window.arrival(band_deg).mask(
        frame["t_s"].to_numpy(dtype=float), frame["deviation_deg"].to_numpy(dtype=float)
    )
    return start


def _station_axis(log: MissionLog, path: str) -> RunAxis:
    gt = log.ground_truth
    if gt.empty:
        return RunAxis(path, "station", None, "no ground truth (station along the tunnel): not a simulated run")
    gt = gt.sort_values(["t_s", "seq"], kind="stable")
    t = gt["t_s"].to_numpy(dtype=float)
    s = gt["station_m"].to_numpy(dtype=float)
    keep = np.isfinite(t) & np.isfinite(s)
    if not keep.any():
        return RunAxis(path, "station", None, "the ground truth has no finite station")
    return RunAxis(path, "station", None, "", t[keep], s[keep])


def align_run(log: MissionLog, alignment: Alignment, events: EventSet | None = None) -> RunAxis:
    """The axis of one run (``events``: its ``mission_events``, found here when not given)."""
    path = str(log.meta.path)
    a = alignment
    if a.mode == "time":
        return RunAxis(path, "time", 0.0)
    if a.mode == "station":
        return _station_axis(log, path)
    if a.mode == "arrival":
        try:
            start = arrival_time(log, a.band_deg)
        except MetricsError as err:
            return RunAxis(path, "arrival", None, err.problem)
        if start is None:
            return RunAxis(path, "arrival", None, f"the heading never came within {a.band_deg:g} deg of the target")
        return RunAxis(path, "arrival", start)
    found = (events if events is not None else mission_events(log)).of_kind(a.event_kind)
    if len(found) <= a.event_index:
        return RunAxis(path, "event", None, f"no {a._event_words()} in this run")
    return RunAxis(path, "event", found[a.event_index].start_s)


def align_runs(
    logs: Sequence[MissionLog], alignment: Alignment, events: Sequence[EventSet | None] | None = None
) -> AlignedRuns:
    """The axes of ``logs`` under ``alignment`` (``events``: one ``EventSet`` or None per log)."""
    if events is not None and len(events) != len(logs):
        raise SettingsError("align_runs", f"{len(events)} event sets for {len(logs)} runs")
    evs = list(events) if events is not None else [None] * len(logs)
    return AlignedRuns(alignment, tuple(align_run(log, alignment, ev) for log, ev in zip(logs, evs)))
