"""Which compass readings had a heading controller engaged: the only ones Table 6 is taken over (DESIGN 7).

Table 6 measures how well a controller holds a heading. A reading taken while nothing was
holding one says nothing about that, so it is left out of the window and the stretch it
belongs to is named (an ``excluded`` span, ``Engagement.excluded``):

* **Flight modes** (ArduPilot logs, ``MissionLog.modes``): a reading counts when the mode
  active at its stamp holds a heading (``uuvlab.logs.ardusub.HEADING_HOLD``: MANUAL, ACRO,
  SURFACE and MOTOR_DETECT do not). Readings before the first mode record are left out
  ("flight mode unknown"), and so is the whole log when it records no mode at all.
* **A silent node** (every other log with commands: ``thrusters``, else ``control``): a
  reading is left out when the last command before it is older than the command timeout
  (``command_timeout_s``, 0.5 s: the vehicle's thrust watchdog zeroes the thrusters then, so
  nothing controls the heading) and older than ``gap_factor`` times the log's typical command
  interval (a log recorded with slow command topics is not silent), and the node has had at
  least one compass reading since that command without answering it. The last condition keeps
  the first reading after a compass gap: the node had nothing to answer during the gap.
  ArduPilot logs are judged by their modes only: their command rate is the telemetry's.
* **No target**: readings before the first target that no fallback covers are dropped by
  ``deviation.heading_deviation``; they are named here too.

A log without modes or commands (a heading-only log) has every reading engaged.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from uuvlab.logs.ardusub import DERIVED, holds_heading

from .events import Event, flag_spans
from .settings import COMMAND_TIMEOUT_S

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog

    from .deviation import DeviationSeries

#: At most this many excluded spans are named in one line (the rest are counted).
NAMED_SPANS = 4
KIND = "excluded"


@dataclass(frozen=True, eq=False)
class Engagement:
    """Per reading of a ``DeviationSeries``: whether a heading controller was engaged, and the
    stretches left out (``excluded`` events: label = why, ``start_s`` .. ``end_s``, detail = readings)."""

    engaged: np.ndarray
    excluded: tuple[Event, ...]
    #: what decided: "flight modes", "node commands", or "" (nothing to tell: every reading counts)
    basis: str

    @property
    def any_engaged(self) -> bool:
        """True when at least one reading had a controller engaged."""
        return bool(self.engaged.any())

    def describe(self, limit: int = NAMED_SPANS) -> str:
        """The excluded stretches in one line ("" for none), e.g. ``MANUAL (...) 0.0-23.7 s``."""
        shown = [f"{e.label} {e.start_s:.1f}-{(e.end_s or e.start_s):.1f} s" for e in self.excluded[:limit]]
        more = len(self.excluded) - limit
        return "; ".join(shown) + (f"; and {more} more" if more > 0 else "")


def _mode_labels(log: MissionLog, t_s: np.ndarray) -> np.ndarray | None:
    """Per reading, why its flight mode is no heading hold ("" where it is one); None for a log without modes."""
    if log.meta.format not in DERIVED:
        return None
    modes = log.modes
    labels = np.full(t_s.shape, "flight mode unknown (before the first mode record)", dtype=object)
    if modes.empty:
        labels[:] = "flight mode not recorded (no MODE or HEARTBEAT message)"
        return labels
    modes = modes.sort_values("t_s", kind="stable")
    change_t = modes["t_s"].to_numpy(dtype=float)
    names = modes["mode"].astype(str).to_numpy()
    idx = np.searchsorted(change_t, t_s, side="right") - 1
    for i in np.unique(idx[idx >= 0]).tolist():
        holds, why = holds_heading(names[i])
        labels[idx == i] = "" if holds else f"{names[i]} ({why})"
    return labels


def _silent(log: MissionLog, t_s: np.ndarray, timeout_s: float, gap_factor: float) -> np.ndarray | None:
    """Per reading, whether the node had gone silent (see the module docstring); None for a log without commands."""
    if log.meta.format in DERIVED:
        return None
    table = log.thrusters if not log.thrusters.empty else log.control
    if table.empty:
        return None
    cmd = np.sort(table["t_s"].to_numpy(dtype=float))
    steps = np.diff(cmd)
    typical = float(np.median(steps[steps > 0])) if (steps > 0).any() else 0.0
    limit = max(timeout_s, gap_factor * typical)
    j = np.searchsorted(cmd, t_s, side="right") - 1
    last = np.where(j >= 0, cmd[np.clip(j, 0, None)], -np.inf)
    # readings the node had since its last command, before this one: it had something to answer
    waiting = np.arange(t_s.size) - np.searchsorted(t_s, last, side="right")
    silent: np.ndarray = ((t_s - last) > limit) & (waiting >= 1)
    return silent


def _spans(t_s: np.ndarray, labels: np.ndarray) -> tuple[Event, ...]:
    """``excluded`` events of consecutive equal non-empty labels, each counting its readings."""
    found = flag_spans(t_s, labels.astype(str), KIND)
    return tuple(replace(e, detail=e.detail.replace("message", "reading")) for e in found)


def engagement(
    log: MissionLog,
    series: DeviationSeries,
    *,
    command_timeout_s: float = COMMAND_TIMEOUT_S,
    gap_factor: float = 3.0,
) -> Engagement:
    """Which readings of ``series`` (the log's deviation series) had a heading controller engaged."""
    t_s = series.frame["t_s"].to_numpy(dtype=float)
    labels = np.full(t_s.shape, "", dtype=object)
    basis = ""
    modes = _mode_labels(log, t_s)
    if modes is not None:
        labels, basis = modes, "flight modes"
    silent = _silent(log, t_s, command_timeout_s, gap_factor)
    if silent is not None:
        basis = "node commands"
        labels[silent & (labels == "")] = f"node silent (no command for over {command_timeout_s:g} s)"
    excluded = _spans(t_s, labels)
    if series.untargeted_span_s is not None:
        start, end = series.untargeted_span_s
        n = series.untargeted_samples
        excluded = (Event(KIND, "no target yet", start, end, f"{n} reading{'s' if n != 1 else ''}"), *excluded)
    return Engagement(labels == "", excluded, basis)


__all__ = ["COMMAND_TIMEOUT_S", "Engagement", "engagement"]
