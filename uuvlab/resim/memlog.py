"""A simulated run's records as a ``MissionLog``, without a file in between.

The tables are built by the log layer's own table builder (``uuvlab.logs.handlers``),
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

from uuvlab.logs import columns
from uuvlab.logs.contract import TOPIC_TYPES, ConfigText, HeadingReading, RangeReading, Record
from uuvlab.logs.handlers import LAYOUT, Table, finish
from uuvlab.logs.model import LogMeta, MissionLog, TopicInfo
from uuvlab.logs.topicmap import TopicMap
from uuvlab.onboard.topics import (
    COMPASS_TOPIC,
    CONTROL_TOPIC,
    GROUND_TRUTH_TOPIC,
    PLAN_TOPIC,
    TARGET_TOPIC,
    THRUSTER_TOPIC,
)
from uuvlab.replay.engine import no_gc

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
    start_ns = int(lt.min()) if len(lt) else 0
    end_ns = int(lt.max()) if len(lt) else 0
    rank = np.empty(len(lt), dtype=np.int64)
    rank[np.argsort(lt, kind="stable")] = np.arange(len(lt), dtype=np.int64)
    frames = {name: finish(tab, rank, start_ns) for name, tab in tables.items()}
    counts: dict[str, int] = {}
    for r in records:
        counts[r.topic] = counts.get(r.topic, 0) + 1
    span_s = (end_ns - start_ns) / 1e9
    topics = tuple(
        TopicInfo(topic, TOPIC_TYPES.get(topic, ""), n, n / span_s if span_s > 0 else 0.0)
        for topic, n in sorted(counts.items())
    )
    meta = LogMeta(path, fmt, "", start_ns, end_ns, span_s, topics, len(records))
    return MissionLog(meta, frames, [], config, TopicMap(()))
