"""A simulated run's records as a ``MissionLog``, without a file in between.

The tables are built by the log layer's own table builder (``uuvlab.logs.ingest.handlers``),
row for row as a reader fills them from a file, so that scoring a re-simulated run
gives what scoring the same run written and read back gives (every uuv_msgs field
is float64 on the wire, and the sonar's float32 rounding is done by ``RangeReading``).
Writing and reading an hour's run would cost more than simulating it.
"""

from __future__ import annotations

from collections.abc import Sequence
from operator import attrgetter
from typing import Any

import numpy as np

from uuvlab.gcpause import no_gc
from uuvlab.logs import columns
from uuvlab.logs.contract import TOPIC_TYPES, ConfigText, HeadingReading, RangeReading, Record
from uuvlab.logs.ingest.handlers import LAYOUT, Table, finish
from uuvlab.logs.model import LogMeta, MissionLog, TopicInfo
from uuvlab.logs.topicmap import TopicMap
from uuvlab.onboard import PROBES
from uuvlab.onboard.topics import (
    COMPASS_TOPIC,
    CONTROL_TOPIC,
    GROUND_TRUTH_TOPIC,
    PLAN_TOPIC,
    TARGET_TOPIC,
    THRUSTER_TOPIC,
)
from uuvlab.sim.runner import SimRun
from uuvlab.sim.simcolumns import Group, SimColumns

_MESSAGE_TABLE = {
    PLAN_TOPIC: "plan",
    CONTROL_TOPIC: "control",
    THRUSTER_TOPIC: "thrusters",
    GROUND_TRUTH_TOPIC: "ground_truth",
}


def _fill(records: Sequence[Record], tables: dict[str, Table]) -> str | None:
    """Every record into its table, one column chunk per topic (``Table.chunks``); the last config."""
    by_topic: dict[str, list[int]] = {}
    for i, rec in enumerate(records):
        by_topic.setdefault(rec.topic, []).append(i)
    config: str | None = None
    for topic, idx in by_topic.items():
        msgs = [records[i].message for i in idx]
        first = msgs[0]
        if isinstance(first, ConfigText):
            config = msgs[-1].json  # type: ignore[union-attr]  # every message of the topic is a ConfigText
            continue
        if isinstance(first, RangeReading):
            name: str | None = "ranges"
        elif isinstance(first, HeadingReading):
            name = "target" if topic == TARGET_TOPIC else "heading" if topic == COMPASS_TOPIC else None
        else:
            name = _MESSAGE_TABLE.get(topic)
        if name is None:
            continue
        fields = ("stamp_ns", *LAYOUT[name])
        chunk: dict[str, Any] = dict(zip(fields, zip(*map(attrgetter(*fields), msgs))))
        chunk["log_time_ns"] = tuple(records[i].log_time_ns for i in idx)
        chunk["_idx"] = idx
        tables[name].chunks.append(chunk)
    return config


def log_of_records(records: Sequence[Record], path: str, fmt: str = "resim") -> MissionLog:
    """The ``MissionLog`` a reader would build from ``records`` written in their order.

    ``path`` names the run in messages and scores (nothing is read or written there).
    """
    tables = {name: Table(name) for name in columns.TABLES}
    with no_gc():  # hundreds of thousands of acyclic row tuples: the cyclic collector would rescan them all
        config = _fill(records, tables)
    lt = np.fromiter((r.log_time_ns for r in records), dtype=np.int64, count=len(records))
    rank = np.empty(len(lt), dtype=np.int64)
    rank[np.argsort(lt, kind="stable")] = np.arange(len(lt), dtype=np.int64)
    counts: dict[str, int] = {}
    for r in records:
        counts[r.topic] = counts.get(r.topic, 0) + 1
    return _log(tables, rank, lt, counts, config, path, fmt)


def _group_chunk(cols: SimColumns, g: Group, places: np.ndarray) -> dict[str, Any]:
    """One topic's rows as the column chunk ``_fill`` makes from its records."""
    t0, line, rows, n = cols.t0, cols.line, g.rows, len(g.rows)
    chunk: dict[str, Any] = {"log_time_ns": t0 + g.log_ns, "_idx": places}
    if g.table == "heading":
        chunk.update(stamp_ns=t0 + line.compass_ns[rows], heading_deg=cols.heading_deg[rows])
    elif g.table == "target":
        chunk.update(stamp_ns=t0 + line.target_ns[rows], heading_deg=np.array(line.targets)[rows])
    elif g.table == "ranges":
        lo, hi = cols.range_limits
        probe = PROBES[int(line.probe_of[rows[0]])]
        chunk.update(stamp_ns=t0 + line.probe_ns[rows], probe=[probe] * n, range_m=cols.range_m[rows],
                     min_range_m=np.full(n, lo), max_range_m=np.full(n, hi))  # fmt: skip
    elif g.table == "ground_truth":
        chunk["stamp_ns"] = t0 + line.compass_ns[rows]
        for j, name in enumerate(LAYOUT["ground_truth"]):
            chunk[name] = cols.truth[rows, j]
    else:
        fields = ("stamp_ns", *LAYOUT[str(g.table)])
        msgs = [g.message(r) for r in rows.tolist()]
        chunk.update(zip(fields, zip(*map(attrgetter(*fields), msgs))))
    return chunk


def log_of_columns(cols: SimColumns, path: str, fmt: str = "resim") -> MissionLog:
    """``log_of_records(cols.records(), ...)``, built from the columns without a record per message."""
    tables = {name: Table(name) for name in columns.TABLES}
    counts: dict[str, int] = {}
    with no_gc():  # a row tuple per output message: the cyclic collector would rescan them all
        for g, places in cols.iter_groups():
            if len(g.rows) == 0:
                continue
            counts[g.topic] = len(g.rows)
            if g.table is not None:
                tables[g.table].chunks.append(_group_chunk(cols, g, places))
    lt = np.concatenate([cols.t0 + g.log_ns for g in cols.groups])
    rank = np.arange(len(lt), dtype=np.int64)  # the chunks' _idx are already places in log-time order
    return _log(tables, rank, lt, counts, cols.config_json, path, fmt)


def log_of_run(run: SimRun, path: str) -> MissionLog:
    """The ``MissionLog`` of a simulated run: from its columns when it has them, else from its records."""
    made = run.columns
    return log_of_columns(made, path) if made is not None else log_of_records(run.records, path)


def _log(
    tables: dict[str, Table], rank: np.ndarray, lt: np.ndarray, counts: dict[str, int],
    config: str | None, path: str, fmt: str,
) -> MissionLog:  # fmt: skip
    start_ns = int(lt.min()) if len(lt) else 0
    end_ns = int(lt.max()) if len(lt) else 0
    frames = {name: finish(tab, rank, start_ns) for name, tab in tables.items()}
    span_s = (end_ns - start_ns) / 1e9
    topics = tuple(
        TopicInfo(topic, TOPIC_TYPES.get(topic, ""), n, n / span_s if span_s > 0 else 0.0)
        for topic, n in sorted(counts.items())
    )
    meta = LogMeta(path, fmt, "", start_ns, end_ns, span_s, topics, len(lt))
    return MissionLog(meta, frames, [], config, TopicMap(()))
