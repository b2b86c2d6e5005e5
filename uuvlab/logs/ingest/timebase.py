"""One time axis per log: header stamps checked against log time, topic by topic.

A recorder stores every message with its log time (the recorder's clock); the
header stamp is the sender's clock. They are often different clocks: simulated
time against the wall clock (``use_sim_time`` recordings start the stamps at 0),
stamps since the sensor's boot, stamps left at 0, one driver stamping on its
own. Metrics align heading and target by stamp and replay orders its inputs by
stamp, so mixed clocks give wrong numbers, not only wrong axes.

Per topic the offsets ``log time - header stamp`` decide (``classify``):

- ``header``: the stamps are on the log's clock (median offset within
  ``AGREE_S``): kept as they are;
- ``offset``: another clock that runs with the log's (the offsets stay within
  a band): shifted onto log time by the clock's offset (topics whose offsets agree
  share one clock and one shift, so their relative timing is kept);
- ``log_time``: stamps 0, missing, frozen or drifting: the log time is used.

Single stamps further than ``OUTLIER_S`` from the rest of their topic get the
message's log time. The log's axis (``TimeBase.axis``) is ``header`` when every
mapped topic is on the log's clock, else ``log_time``; either way ``t_s`` runs
from the earliest stamp or log time of the log, so it lies in [0, duration].
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..issues import LogIssue
from ..topicmap import TopicMap

S = 1_000_000_000
#: median |log time - stamp| under which a topic's stamps are taken to be on the log's clock
AGREE_S = 10.0
#: a single stamp this far from its topic's usual offset is damaged: its log time is used
OUTLIER_S = 30.0
#: offsets of two topics this close: one clock
SAME_CLOCK_S = 2.0


@dataclass(frozen=True)
class TopicClock:
    """How one topic's header stamps relate to log time, and what was done with them."""

    topic: str
    kind: str  # "header" | "offset" | "log_time"
    offset_ns: int  # added to the header stamps (kind "offset")
    reason: str
    outliers: int = 0


@dataclass(frozen=True)
class TimeBase:
    """The log's time axis and the per-topic clocks behind it."""

    axis: str  # "header" | "log_time"
    clocks: tuple[TopicClock, ...]

    def note(self) -> str:
        """One line for ``meta`` and ``inspect``: the axis and what was changed to get it."""
        groups = self.changed()
        if not groups:
            return "header stamps (on the recorder's clock)"
        return "log time; " + "; ".join(f"{', '.join(topics)}: {reason}" for reason, topics in groups.items())

    def changed(self) -> dict[str, list[str]]:
        """The topics whose stamps were changed, by what was done (one clock: one entry)."""
        out: dict[str, list[str]] = {}
        for c in self.clocks:
            if c.kind != "header" or c.outliers:
                out.setdefault(c.reason, []).append(c.topic)
        return out


def classify(topic: str, stamp: np.ndarray, log_time: np.ndarray) -> tuple[TopicClock, float]:
    """The clock of one topic from its stamps and log times (int64 ns), with its median offset in s."""
    n = len(stamp)
    if (stamp <= 0).sum() * 2 >= n:
        return TopicClock(topic, "log_time", 0, "header stamps are 0 or missing: log time used"), 0.0
    if n >= 3 and np.ptp(stamp) == 0 and np.ptp(log_time) > 0:
        return TopicClock(topic, "log_time", 0, "header stamps never change: log time used"), 0.0
    d_ns = log_time - stamp
    d = d_ns.astype(np.float64) / S
    med = float(np.median(d))
    near = np.abs(d - med) <= OUTLIER_S
    outliers = int(len(d) - near.sum())
    core = d[near]
    if not len(core):  # an even count split into two far clusters: the median lies between, near none
        return TopicClock(topic, "log_time", 0, "header stamps agree with no one clock: log time used"), med
    if abs(med) <= AGREE_S:
        why = f"{outliers} stamp(s) over {OUTLIER_S:g} s from log time replaced by log time"
        return TopicClock(topic, "header", 0, why, outliers), med
    span = float(np.ptp(log_time)) / S
    spread = float(np.percentile(core, 95) - np.percentile(core, 5))
    if spread > max(1.0, 0.02 * span):
        why = f"header stamps drift against log time ({spread:.3g} s over {span:.3g} s): log time used"
        return TopicClock(topic, "log_time", 0, why), med
    # the 1st percentile as an order statistic, in integer ns (a float of 1.7e18 ns loses the last digits)
    ordered = np.sort(d_ns[near])
    off = int(ordered[int(0.01 * (len(ordered) - 1))])
    return TopicClock(topic, "offset", off, "", outliers), med


def _share_clocks(found: list[tuple[TopicClock, float]]) -> list[TopicClock]:
    """Topics on another clock whose offsets agree get one shift (the smallest), so they stay in step."""
    offs = sorted((med, k) for k, (c, med) in enumerate(found) if c.kind == "offset")
    out = [c for c, _ in found]
    group: list[int] = []
    last = None
    for med, k in offs + [(float("inf"), -1)]:
        if last is not None and med - last > SAME_CLOCK_S:
            shift = min(out[j].offset_ns for j in group)
            for j in group:
                c = out[j]
                extra = f"; {c.outliers} far stamp(s) replaced by log time" if c.outliers else ""
                why = f"header stamps on another clock, shifted by {shift / S:+.3f} s onto log time{extra}"
                out[j] = TopicClock(c.topic, "offset", shift, why, c.outliers)
            group = []
        group.append(k)
        last = med
    return out


def _row_groups(name: str, df: pd.DataFrame, topic_map: TopicMap) -> list[tuple[str, np.ndarray | None]]:
    """The topics of table ``name``'s rows: (topic, row mask; None = every row)."""
    srcs = topic_map.for_signal(name)
    if not srcs or df.empty:
        return []
    if name != "ranges":
        return [(srcs[0].topic, None)]
    probes: dict[str, list[str]] = {}
    for s in srcs:
        probes.setdefault(s.topic, []).extend((s.probe,) if s.probe else s.probes)
    if len(probes) == 1:
        return [(next(iter(probes)), None)]
    col = df["probe"]
    masks = {p: (col == p).to_numpy(dtype=bool) for p in dict.fromkeys(p for ps in probes.values() for p in ps)}
    return [(t, np.logical_or.reduce([masks[p] for p in ps])) for t, ps in probes.items()]


Groups = dict[str, list[tuple[str, np.ndarray | None]]]


def _per_topic(frames: dict[str, pd.DataFrame], groups: Groups) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per topic, the stamps and log times of its messages (once each: by seq) over every table it feeds."""
    parts: dict[str, list[np.ndarray]] = {}
    for name, df in frames.items():
        if not groups[name]:
            continue
        cols = np.column_stack([df[c].to_numpy(np.int64) for c in ("seq", "stamp_ns", "log_time_ns")])
        for topic, m in groups[name]:
            parts.setdefault(topic, []).append(cols if m is None else cols[m])
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for topic, p in parts.items():
        once = p[0]
        if len(p) > 1 or (len(once) > 1 and np.any(once[1:, 0] == once[:-1, 0])):
            both = np.concatenate(p)
            _, first = np.unique(both[:, 0], return_index=True)  # a message feeding two tables (or rows) counts once
            once = both[np.sort(first)]
        out[topic] = (once[:, 1], once[:, 2])
    return out


def _aligned(st: np.ndarray, lt: np.ndarray, c: TopicClock) -> np.ndarray:
    """A topic's stamps on the log's axis."""
    if c.kind == "log_time":
        return lt.copy()
    out: np.ndarray = st + c.offset_ns
    if c.outliers:
        far = np.abs((lt - out).astype(np.float64) - float(np.median(lt - out))) > OUTLIER_S * S
        out = np.where(far, lt, out)
    return out


def _apply(
    df: pd.DataFrame, groups: list[tuple[str, np.ndarray | None]], clocks: dict[str, TopicClock]
) -> pd.DataFrame:
    """A table with its stamps (and the stamps it links to on the same clock) on the log's axis."""
    todo = [(clocks[t], m) for t, m in groups if t in clocks and (clocks[t].kind != "header" or clocks[t].outliers)]
    if not todo:
        return df
    st, lt = df["stamp_ns"].to_numpy(np.int64), df["log_time_ns"].to_numpy(np.int64)
    new = st.copy()
    links = {c: df[c].to_numpy(np.int64).copy() for c in df.columns if c.endswith("_stamp_ns")}
    for c, m in todo:
        sel = np.ones(len(st), bool) if m is None else m
        new[sel] = _aligned(st[sel], lt[sel], c)
        if c.kind == "offset":
            for arr in links.values():
                arr[sel] += c.offset_ns  # the stamps a uuv_msgs output links to come from the same node's clock
    return df.assign(stamp_ns=new, **links)


def align(
    frames: dict[str, pd.DataFrame],
    topic_map: TopicMap,
    log_start_ns: int,
    log_end_ns: int,
    headerless: Mapping[str, str] | None = None,
) -> tuple[dict[str, pd.DataFrame], TimeBase, int, int, list[LogIssue]]:
    """Put every table on one time axis; returns the tables, the TimeBase, the log's span and the findings.

    ``t_s`` is recomputed from the span's start (the earliest of the log
    times and the aligned stamps), so it lies in [0, duration].
    ``headerless``: topics whose type has no header (topic -> why), stamped
    with log time already; they are on the log-time axis and the note says so.
    """
    groups = {name: _row_groups(name, df, topic_map) for name, df in frames.items()}
    series = _per_topic(frames, groups)
    forced = headerless or {}
    found = [
        (TopicClock(t, "log_time", 0, forced[t]), 0.0) if t in forced else classify(t, st, lt)
        for t, (st, lt) in sorted(series.items())
    ]
    clocks = {c.topic: c for c in _share_clocks(found)}
    out = {name: _apply(df, groups[name], clocks) for name, df in frames.items()}
    moved = {name for name in out if out[name] is not frames[name]}
    axis = "header" if all(c.kind == "header" and not c.outliers for c in clocks.values()) else "log_time"
    base = TimeBase(axis, tuple(clocks.values()))
    start, end = log_start_ns, log_end_ns
    for df in out.values():
        if len(df):
            start, end = min(start, int(df["stamp_ns"].min())), max(end, int(df["stamp_ns"].max()))
    if start != log_start_ns or moved:
        # t_s from the span's start; a table nothing moved keeps its column when the start did not move
        out = {
            name: df.assign(t_s=(df["stamp_ns"].to_numpy(np.int64) - start) / 1e9)
            if start != log_start_ns or name in moved
            else df
            for name, df in out.items()
        }
    med = {c.topic: m for c, m in found}
    issues = []
    for reason, topics in base.changed().items():
        offsets = ", ".join(dict.fromkeys(f"{med[t]:+.3f} s" for t in topics))
        named = f"; topics: {', '.join(topics)}" if len(topics) > 1 else ""
        said = (
            reason if topics[0] in forced else f"{reason} (median log time - stamp {offsets})"
        )  # no stamps to compare
        issues.append(LogIssue("stamp-timebase", f"{said}{named}", topics[0]))
    return out, base, start, end, issues
