"""Mission events: what happened when in a run, for markers and shaded spans on every plot.

``mission_events(log, ...) -> EventSet`` finds, from a ``MissionLog`` alone:

* ``target``: each change of the target heading by ``TARGET_STEP_DEG`` (1 deg) or
  more from the last one reported (a new value on /heading/target; the first
  message is a change only when it differs from the recorded config's initial
  target: without one it is where the mission starts, not a change). A bend
  shows as a run of target changes.
* ``status``: spans of planner plans whose status is not ``OK`` (``ONE_SIDE``,
  ``NO_WALLS``, ``NO_HEADING``), from the first plan of the status to the next
  plan of another status (or the last plan).
* ``saturation``: spans of thruster commands flagged ``saturated`` (some thrust
  at its limit; heading priority scaled the forces) or ``yaw_saturated`` (even
  the yaw moment did not fit), the same way.
* ``gap``: stretches with no compass reading, or no plan (sonar frame), longer
  than ``gap_factor`` times the median interval (``deviation.find_gaps``).
* ``mode``: flight-mode changes, when the log has a ``modes`` table (ArduSub
  logs: columns ``t_s`` and ``mode``).

and, when given: ``window`` (the evaluation window of a ``RunScore``, a span),
``excluded`` (a ``RunScore.excluded``: the stretches left out of Table 6 because no heading
controller was engaged, each a span labelled with why: a flight mode without heading hold,
a silent node, no target yet) and ``divergence`` (the first divergence of a ``ReplayResult``).

The log's issues have no time of their own: they are kept apart, as
``EventSet.notes``, for the page to list beside the plots.
All times are seconds from the log's start (``t_s``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from uuvlab.onboard import wrap180
from uuvlab.onboard.messages import PlanStatus

from .deviation import find_gaps

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog
    from uuvlab.replay.comparison import Divergence

#: Every event kind, in the order a legend lists them.
KINDS = ("target", "status", "saturation", "gap", "mode", "excluded", "window", "divergence")
#: The least move of the target heading that is a target change: a target derived from a continuous
#: signal (an ArduSub log's heading-hold target) wanders by hundredths of a degree.
TARGET_STEP_DEG = 1.0
#: Columns of ``EventSet.to_pandas()``.
EVENT_COLUMNS = ("kind", "label", "start_s", "end_s", "detail")


@dataclass(frozen=True)
class Event:
    """One event: an instant (``end_s`` None) or a span ``[start_s, end_s]``, with a short label."""

    kind: str
    label: str
    start_s: float
    end_s: float | None = None
    detail: str = ""

    @property
    def is_span(self) -> bool:
        """True for a span (shaded), False for an instant (a marker line)."""
        return self.end_s is not None


@dataclass(frozen=True)
class EventSet:
    """The events of one run, in time order (ties in ``KINDS`` order), and its log issues as notes."""

    path: str
    events: tuple[Event, ...]
    notes: tuple[str, ...] = ()

    def of_kind(self, *kinds: str) -> tuple[Event, ...]:
        """The events of the given kinds, in time order."""
        return tuple(e for e in self.events if e.kind in kinds)

    def first(self, kind: str) -> Event | None:
        """The earliest event of ``kind``, or None."""
        found = self.of_kind(kind)
        return found[0] if found else None

    def kinds(self) -> tuple[str, ...]:
        """The kinds present, in ``KINDS`` order."""
        have = {e.kind for e in self.events}
        return tuple(k for k in KINDS if k in have)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``path``, ``events`` (each as ``EVENT_COLUMNS``) and ``notes``."""
        return {"path": self.path, "events": [asdict(e) for e in self.events], "notes": list(self.notes)}

    def to_pandas(self) -> pd.DataFrame:
        """One row per event, the columns of ``EVENT_COLUMNS``."""
        return pd.DataFrame([asdict(e) for e in self.events], columns=list(EVENT_COLUMNS))


def target_changes(log: MissionLog, min_change_deg: float = TARGET_STEP_DEG) -> tuple[Event, ...]:
    """A ``target`` event where the target heading moves ``min_change_deg`` or more (wrapped) from the
    last reported target (see the module docstring)."""
    tgt = log.target
    if tgt.empty:
        return ()
    tgt = tgt.sort_values(["stamp_ns", "seq"], kind="stable")
    t = tgt["t_s"].to_numpy(dtype=float)
    value = tgt["heading_deg"].to_numpy(dtype=float)
    cfg = log.controller_config()
    previous = None if cfg is None else cfg.initial_target_heading_deg
    out = []
    for ti, vi in zip(t.tolist(), value.tolist()):
        if not np.isfinite(vi):
            continue
        if previous is None:
            previous = vi
        elif vi != previous and abs(wrap180(vi - previous)) >= min_change_deg:
            out.append(Event("target", f"target {vi:g} deg", ti, None, f"from {previous:g} deg"))
            previous = vi
    return tuple(out)


def flag_spans(t_s: np.ndarray, labels: np.ndarray, kind: str) -> tuple[Event, ...]:
    """Spans of consecutive equal non-empty ``labels`` over sorted times ``t_s``.

    A span runs from its first sample to the next sample with another label
    (the last sample when it lasts to the end); an empty label is no event.
    """
    n = len(t_s)
    if not n:
        return ()
    lab = np.asarray(labels).astype(str)
    # run-length boundaries, found at once: an hour of 20 Hz commands is 72 000 labels
    starts = np.concatenate([[0], np.flatnonzero(lab[1:] != lab[:-1]) + 1])
    ends = np.concatenate([starts[1:], [n]])
    out = []
    for i, j in zip(starts.tolist(), ends.tolist()):
        if lab[i]:
            end = float(t_s[j]) if j < n else float(t_s[n - 1])
            count = j - i
            out.append(Event(kind, str(lab[i]), float(t_s[i]), end, f"{count} message{'s' if count != 1 else ''}"))
    return tuple(out)


def status_spans(log: MissionLog) -> tuple[Event, ...]:
    """``status`` spans of plans whose status is not ``OK``."""
    plan = log.plan
    if plan.empty:
        return ()
    plan = plan.sort_values(["stamp_ns", "seq"], kind="stable")
    status = plan["status"].astype(str).to_numpy()
    labels = np.where(status == PlanStatus.OK, "", status)
    return flag_spans(plan["t_s"].to_numpy(dtype=float), labels, "status")


def saturation_spans(log: MissionLog) -> tuple[Event, ...]:
    """``saturation`` spans of thruster commands flagged saturated (``yaw saturated`` wins)."""
    thr = log.thrusters
    if thr.empty:
        return ()
    thr = thr.sort_values(["stamp_ns", "seq"], kind="stable")
    sat = thr["saturated"].fillna(False).to_numpy(dtype=bool)
    yaw = thr["yaw_saturated"].fillna(False).to_numpy(dtype=bool)
    labels = np.where(yaw, "yaw saturated", np.where(sat, "saturated", ""))
    return flag_spans(thr["t_s"].to_numpy(dtype=float), labels, "saturation")


def gap_spans(log: MissionLog, gap_factor: float = 3.0) -> tuple[Event, ...]:
    """``gap`` spans in the compass readings and in the plans (sonar frames)."""
    out: list[Event] = []
    for table, what in ((log.heading, "compass"), (log.plan, "sonar frames")):
        if table.empty:
            continue
        t = np.sort(table["t_s"].to_numpy(dtype=float))
        gaps, nominal, _ = find_gaps(t, gap_factor)
        for g in gaps:
            detail = f"{g.duration_s:.3g} s without {what} (typical {nominal:.3g} s)" if nominal else ""
            out.append(Event("gap", f"no {what}", g.start_s, g.start_s + g.duration_s, detail))
    return tuple(out)


def mode_changes(log: MissionLog) -> tuple[Event, ...]:
    """A ``mode`` event at each change of flight mode, when the log has a ``modes`` table."""
    modes = getattr(log, "modes", None)
    if not isinstance(modes, pd.DataFrame) or modes.empty or not {"t_s", "mode"} <= set(modes.columns):
        return ()
    modes = modes.sort_values("t_s", kind="stable")
    out = []
    previous = None
    for t, mode in zip(modes["t_s"].to_numpy(dtype=float).tolist(), modes["mode"].astype(str).tolist()):
        if mode != previous:
            out.append(Event("mode", mode, t, None, "" if previous is None else f"from {previous}"))
        previous = mode
    return tuple(out)


def window_span(start_s: float | None, end_s: float | None) -> tuple[Event, ...]:
    """The evaluation window as one ``window`` span (none when the window is empty)."""
    if start_s is None or end_s is None or not (np.isfinite(start_s) and np.isfinite(end_s)):
        return ()
    return (Event("window", "evaluation window", float(start_s), float(end_s)),)


def divergence_marker(divergence: Divergence | None) -> tuple[Event, ...]:
    """The first divergence of a replay as one ``divergence`` event (none when it did not diverge)."""
    if divergence is None:
        return ()
    d = divergence
    detail = f"recorded {d.recorded!r}, re-run {d.rerun!r}; input: {d.input}"
    return (Event("divergence", f"first divergence: {d.table}.{d.signal}", float(d.t_s), None, detail),)


def mission_events(
    log: MissionLog,
    *,
    window: tuple[float | None, float | None] | None = None,
    divergence: Divergence | None = None,
    gap_factor: float = 3.0,
    excluded: tuple[Event, ...] = (),
) -> EventSet:
    """Every event of a run (see the module docstring).

    ``window`` is ``(window_start_s, window_end_s)`` of a RunScore's figures;
    ``divergence`` a ``ReplayResult.first_divergence``; ``excluded`` a ``RunScore.excluded``.
    """
    found = (
        target_changes(log)
        + status_spans(log)
        + saturation_spans(log)
        + gap_spans(log, gap_factor)
        + mode_changes(log)
        + tuple(excluded)
        + (window_span(*window) if window is not None else ())
        + divergence_marker(divergence)
    )
    order = {k: i for i, k in enumerate(KINDS)}
    events = tuple(sorted(found, key=lambda e: (e.start_s, order[e.kind])))
    return EventSet(str(log.meta.path), events, tuple(str(i) for i in log.issues))
