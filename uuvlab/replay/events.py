"""Recorded inputs -> the event sequence the onboard controller consumes.

Two orders (DESIGN 6):

- ``"links"``: the order the node consumed its inputs, rebuilt from the
  causal links the node recorded. Each topic is consumed in stamp order (one
  FIFO subscriber per topic); how compass readings interleave with sonar
  readings is read off the outputs: a control's ``plan_stamp_ns`` says which
  frame had completed before that compass reading, a plan's
  ``heading_stamp_ns`` says which compass reading had arrived before the
  reading that completed it.
- ``"log"``: log-time order over all topics, ties in file order (``seq``):
  what is left for a foreign log with no links.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
import pandas as pd

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog

RANGE, HEADING, TARGET = 0, 1, 2
Order = Literal["auto", "links", "log"]

# One event: (kind, stamp_ns, probe, value, min_range_m, max_range_m, source row).
Event = tuple[int, int, str, float, float, float, int]


@dataclass(frozen=True)
class EventStream:
    """The events in the order chosen, and how that order was decided."""

    events: list[Event]
    order: str
    links_used: int
    order_differences: int  # compass readings placed differently than log order would


def has_links(log: MissionLog) -> bool:
    """True when the log's recorded outputs carry the causal-link stamps."""
    plan, control = log.plan, log.control
    return (len(control) > 0 and bool((control["plan_stamp_ns"] != 0).any())) or (
        len(plan) > 0 and bool((plan["heading_stamp_ns"] != 0).any())
    )


def _ranges(log: MissionLog) -> tuple[pd.DataFrame, np.ndarray]:
    r = log.ranges.sort_values(["stamp_ns", "seq"], kind="stable")
    return r, r["stamp_ns"].to_numpy(np.int64)


def _range_events(r: pd.DataFrame) -> list[Event]:
    return list(
        zip(
            [RANGE] * len(r),
            r["stamp_ns"].tolist(),
            r["probe"].tolist(),
            r["range_m"].tolist(),
            r["min_range_m"].tolist(),
            r["max_range_m"].tolist(),
            r["seq"].tolist(),
        )
    )


def _value_events(df: pd.DataFrame, kind: int) -> list[Event]:
    n = len(df)
    return list(
        zip(
            [kind] * n,
            df["stamp_ns"].tolist(),
            [""] * n,
            df["heading_deg"].tolist(),
            [0.0] * n,
            [0.0] * n,
            df["seq"].tolist(),
        )
    )


def log_order(log: MissionLog) -> EventStream:
    """All inputs by log time (``seq``)."""
    parts = [_range_events(log.ranges), _value_events(log.heading, HEADING), _value_events(log.target, TARGET)]
    events = [e for part in parts for e in part]
    events.sort(key=lambda e: e[6])
    return EventStream(events, "log", 0, 0)


def _lookup(keys: np.ndarray, values: np.ndarray, wanted: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """values[keys == wanted] for each wanted (keys sorted), and whether it was found.

    Stays in int64 throughout: nanosecond stamps do not survive a float64.
    """
    if len(keys) == 0:
        return np.zeros(len(wanted), np.int64), np.zeros(len(wanted), bool)
    k = np.searchsorted(keys, wanted, side="left")
    kk = np.minimum(k, len(keys) - 1)
    found = (k < len(keys)) & (keys[kk] == wanted)
    return values[kk], found


def _compass_slots(
    log: MissionLog, heading: pd.DataFrame, range_stamps: np.ndarray, plan: pd.DataFrame, p_complete: np.ndarray
) -> tuple[np.ndarray, int]:
    """For each compass reading (stamp order), the index of the sonar event it
    was consumed just before: from its control's plan link, else from the plans'
    heading links, else (no link at all) after everything."""
    h_stamps = heading["stamp_ns"].to_numpy(np.int64)
    p_stamps = plan["stamp_ns"].to_numpy(np.int64)
    slots = np.full(len(h_stamps), len(range_stamps), dtype=np.int64)
    resolved = np.zeros(len(h_stamps), bool)
    control = log.control.sort_values(["stamp_ns", "seq"], kind="stable").drop_duplicates("stamp_ns")
    if len(control):
        used, has = _lookup(
            control["stamp_ns"].to_numpy(np.int64), control["plan_stamp_ns"].to_numpy(np.int64), h_stamps
        )
        complete_of_used, found = _lookup(p_stamps, p_complete, used)
        before_any = has & (used == 0)
        after_plan = has & found & (used != 0)
        slots = np.where(before_any, 0, np.where(after_plan, complete_of_used + 1, slots))
        resolved |= before_any | after_plan
    if len(plan):
        # Just before the first completing reading whose plan had seen this compass reading.
        seen = np.minimum.accumulate(plan["heading_stamp_ns"].to_numpy(np.int64)[::-1])[::-1]
        j = np.searchsorted(seen, h_stamps, side="left")
        from_plans = np.where(j < len(plan), p_complete[np.minimum(j, len(plan) - 1)], len(range_stamps))
        slots = np.where(resolved, slots, from_plans)
        resolved |= j < len(plan)
    return slots, int(resolved.sum())


def link_order(log: MissionLog) -> EventStream:
    """Inputs in the order the node consumed them, rebuilt from the recorded links."""
    r, r_stamps = _ranges(log)
    heading = log.heading.sort_values(["stamp_ns", "seq"], kind="stable")
    plan = log.plan.sort_values(["stamp_ns", "seq"], kind="stable")
    # The sonar reading that completed each plan: the last one carrying its stamp.
    p_complete = np.searchsorted(r_stamps, plan["stamp_ns"].to_numpy(np.int64), side="right") - 1
    slots, links = _compass_slots(log, heading, r_stamps, plan, p_complete)
    # Merge keys: sonar event i -> 2i+1; a compass reading before sonar event s -> 2s.
    keys = np.concatenate([np.arange(len(r), dtype=np.int64) * 2 + 1, slots * 2])
    merged = _range_events(r) + _value_events(heading, HEADING)
    order = np.argsort(keys, kind="stable")
    events = [merged[i] for i in order.tolist()]
    targets = log.target.sort_values(["stamp_ns", "seq"], kind="stable")
    if len(targets):
        # Targets (latched, rare) go before the first input stamped at or after them.
        stamps = np.maximum.accumulate(np.concatenate([r_stamps, heading["stamp_ns"].to_numpy(np.int64)])[order])
        where = np.searchsorted(stamps, targets["stamp_ns"].to_numpy(np.int64), side="left")
        for pos, ev in sorted(zip(where.tolist(), _value_events(targets, TARGET)), key=lambda x: -x[0]):
            events.insert(pos, ev)
    r_seq = r["seq"].to_numpy(np.int64)
    differences = _order_differences(heading["seq"].to_numpy(np.int64), slots, p_complete, r_seq)
    return EventStream(events, "links", links, differences)


def _order_differences(h_seq: np.ndarray, slots: np.ndarray, p_complete: np.ndarray, r_seq: np.ndarray) -> int:
    """Compass readings that see a different number of completed frames in log order."""
    if len(p_complete) == 0:
        return 0
    by_links = np.searchsorted(np.sort(p_complete), slots, side="left")
    by_log = np.searchsorted(np.sort(r_seq[p_complete]), h_seq, side="left")
    return int(np.count_nonzero(by_links != by_log))


def build_events(log: MissionLog, order: Order = "auto") -> EventStream:
    """The input events of ``log`` in the order asked for (``auto``: links when present)."""
    if order == "log" or (order == "auto" and not has_links(log)):
        return log_order(log)
    return link_order(log)
