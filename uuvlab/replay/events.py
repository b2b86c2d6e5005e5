"""Recorded inputs -> the event sequence the onboard controller consumes.

Two orders (DESIGN 6):

- ``"links"``: the order the node consumed its inputs, rebuilt from the
  causal links the node recorded. Each topic is consumed in stamp order (one
  FIFO subscriber per topic); how compass readings interleave with sonar
  readings is read off the outputs: a control's ``plan_stamp_ns`` says which
  frame had completed before that compass reading, a plan's
  ``heading_stamp_ns`` says which compass reading had arrived before the
  reading that completed it.
  Which range readings the node had consumed when a frame completed is the
  plan's ``range_order`` (the probes of the readings consumed since the
  previous plan, in the order consumed; the last completed the frame): the
  probe topics have a thread each too, so stamp order is not the node's
  order at the edge of a silence (or anywhere under load). Targets go just
  before the first output whose ``target_stamp_ns`` says it had them. Logs
  recorded before those links existed order the readings by stamp and the
  targets by stamp.
- ``"log"``: log-time order over all topics, ties in file order (``seq``):
  what is left for a foreign log with no links.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
import pandas as pd

from uuvlab.onboard import PROBES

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


def _consumed(r: pd.DataFrame, plan: pd.DataFrame) -> tuple[np.ndarray, np.ndarray] | None:
    """The range rows (positions in ``r``, stamp order) in the order the node consumed them, and
    the position in that order of the reading that completed each plan (plans in stamp order).

    Read off the plans' ``range_order``: each probe topic is consumed in stamp order (one FIFO
    subscriber per topic), so the digits say which reading came next. None when the log does
    not carry it (recorded before it existed), or when it does not add up (a reading the node
    consumed is missing from the log, or a frame's readings are not the ones its plan lists).
    """
    if len(plan) == 0:
        return None
    probe = r["probe"].to_numpy()
    r_stamps = r["stamp_ns"].to_numpy(np.int64)
    cut = plan[[f"{p}_stamp_ns" for p in PROBES]].to_numpy(np.int64)
    orders = plan["range_order"].tolist() if "range_order" in plan else []
    if not orders or not all(orders):
        return _cut_order(r, r_stamps, probe, cut)
    queues = [deque(np.flatnonzero(probe == p).tolist()) for p in PROBES]
    order: list[int] = []
    complete: list[int] = []
    for k, digits in enumerate(orders):
        for d in digits:
            i = ord(d) - 48
            if not 0 <= i < len(PROBES) or not queues[i]:
                return None
            row = queues[i].popleft()
            order.append(row)
            if r_stamps[row] > cut[k, i]:
                return None  # the frame would hold a reading its plan does not list
        complete.append(len(order) - 1)
    taken = np.zeros(len(r), bool)
    taken[order] = True
    rest = np.flatnonzero(~taken)  # consumed after the last plan: stamp order
    return np.concatenate([np.asarray(order, np.int64), rest]), np.asarray(complete, np.int64)


def _cut_order(
    r: pd.DataFrame, r_stamps: np.ndarray, probe: np.ndarray, cut: np.ndarray
) -> tuple[np.ndarray, np.ndarray] | None:
    """For a log without ``range_order``: each frame's readings are the ones its plan lists (the
    range stamps), consumed in stamp order, the last of them completing it. Exact when stamp order
    within a frame does not complete it early (what a log of this kind cannot tell)."""
    batch = np.full(len(r), len(cut), np.int64)  # the plan whose frame took each reading
    for i, p in enumerate(PROBES):
        rows = np.flatnonzero(probe == p)
        # a reading belongs to the first plan whose listed reading of this probe is at or after it
        k = np.searchsorted(np.maximum.accumulate(cut[:, i]), r_stamps[rows], side="left")
        batch[rows] = k
    rows = np.lexsort((np.arange(len(r)), batch))  # by plan, then stamp order (r is in stamp order)
    counts = np.bincount(batch, minlength=len(cut) + 1)[: len(cut)]
    if np.any(counts == 0):
        return None  # a plan with no reading of its own: not a cut this log can be replayed by
    return rows, np.cumsum(counts) - 1


def _target_links(log: MissionLog, plan: pd.DataFrame, heading: pd.DataFrame) -> tuple[np.ndarray, np.ndarray] | None:
    """``target_stamp_ns`` of each plan (stamp order) and of each compass reading's control
    (-1 where a reading has no control); None when the log records no target links."""
    control = log.control.sort_values(["stamp_ns", "seq"], kind="stable").drop_duplicates("stamp_ns")
    if "target_stamp_ns" not in plan or "target_stamp_ns" not in control:
        return None
    p_links = plan["target_stamp_ns"].to_numpy(np.int64)
    c_links = control["target_stamp_ns"].to_numpy(np.int64)
    if not (p_links.any() or c_links.any()):
        return None
    used, has = _lookup(control["stamp_ns"].to_numpy(np.int64), c_links, heading["stamp_ns"].to_numpy(np.int64))
    return p_links, np.where(has, used, -1)


def link_order(log: MissionLog) -> EventStream:
    """Inputs in the order the node consumed them, rebuilt from the recorded links."""
    r, r_stamps = _ranges(log)
    heading = log.heading.sort_values(["stamp_ns", "seq"], kind="stable")
    plan = log.plan.sort_values(["stamp_ns", "seq"], kind="stable")
    consumed = _consumed(r, plan)
    if consumed is not None:
        rows, p_complete = consumed
        r = r.iloc[rows]
        r_stamps = r_stamps[rows]
    else:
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
        t_stamps = targets["stamp_ns"].to_numpy(np.int64)
        t_links = _target_links(log, plan, heading)
        if t_links is not None:
            # Each target goes just before the first output that had it (or a later one): an
            # output's target_stamp_ns is the stamp of the last target consumed before it.
            p_links, c_links = t_links
            used = np.full(len(r), -1, np.int64)
            ok = p_complete >= 0
            used[p_complete[ok]] = p_links[ok]
            seen = np.maximum.accumulate(np.concatenate([used, c_links])[order])
            where = np.searchsorted(seen, t_stamps, side="left")
        else:
            # Targets (latched, rare) go before the first input stamped at or after them.
            stamps = np.maximum.accumulate(np.concatenate([r_stamps, heading["stamp_ns"].to_numpy(np.int64)])[order])
            where = np.searchsorted(stamps, t_stamps, side="left")
        # From the back, so that positions stay valid; targets at one position keep their order.
        placed = sorted(enumerate(zip(where.tolist(), _value_events(targets, TARGET))), key=lambda x: (-x[1][0], -x[0]))
        for _i, (pos, ev) in placed:
            events.insert(pos, ev)
    r_seq = r["seq"].to_numpy(np.int64)
    differences = _order_differences(heading["seq"].to_numpy(np.int64), slots, p_complete, r_seq)
    return EventStream(events, "links", links, differences)


def _order_differences(h_seq: np.ndarray, slots: np.ndarray, p_complete: np.ndarray, r_seq: np.ndarray) -> int:
    """Compass readings that see a different number of completed frames in log order.

    In log order a frame is complete once the last of its readings *in the file* has come,
    which is not always the reading that completed it on the node (the recorder and the node
    receive the probe topics in their own orders): the file position of each frame is the
    largest ``seq`` among the readings it consumed.
    """
    if len(p_complete) == 0:
        return 0
    by_links = np.searchsorted(np.sort(p_complete), slots, side="left")
    ends = np.unique(p_complete[p_complete >= 0])  # each frame's last reading, consumption order
    frame_seq = np.full(len(p_complete), -1, np.int64)  # a frame before any reading: before all
    if len(ends):
        starts = np.concatenate([[0], ends[:-1] + 1])
        seg_max = np.maximum.reduceat(r_seq[: ends[-1] + 1], starts)
        ok = p_complete >= 0
        frame_seq[ok] = seg_max[np.searchsorted(ends, p_complete[ok])]
    by_log = np.searchsorted(np.sort(frame_seq), h_seq, side="left")
    return int(np.count_nonzero(by_links != by_log))


def build_events(log: MissionLog, order: Order = "auto") -> EventStream:
    """The input events of ``log`` in the order asked for (``auto``: links when present)."""
    if order == "log" or (order == "auto" and not has_links(log)):
        return log_order(log)
    return link_order(log)
