"""Small MissionLogs built by hand: tables with exactly the contract columns, a LogMeta."""

from __future__ import annotations

import json
from collections.abc import Iterable
from typing import Any

import numpy as np
import pandas as pd

from uuvlab.logs.columns import TABLES
from uuvlab.logs.model import LogMeta, MissionLog
from uuvlab.logs.topicmap import TopicMap
from uuvlab.onboard import ControllerConfig


def table(name: str, rows: Iterable[dict[str, Any]] = ()) -> pd.DataFrame:
    """A signal table with exactly the contract columns; stamps from ``t_s``."""
    cols = TABLES[name]
    out: list[dict[str, Any]] = []
    for i, row in enumerate(rows):
        r = dict.fromkeys(cols, np.nan)
        r.update(row)
        if pd.isna(r["stamp_ns"]):
            r["stamp_ns"] = int(round(r["t_s"] * 1e9))
        r["log_time_ns"] = r["stamp_ns"] if pd.isna(r["log_time_ns"]) else r["log_time_ns"]
        r["seq"] = i if pd.isna(r["seq"]) else r["seq"]
        out.append(r)
    frame = pd.DataFrame(out, columns=list(cols))
    for c in ("stamp_ns", "log_time_ns", "seq"):
        frame[c] = frame[c].astype("int64")
    return frame


def headings(t_s: Iterable[float], deg: Iterable[float]) -> pd.DataFrame:
    """Compass table from two sequences."""
    return table("heading", [{"t_s": float(t), "heading_deg": float(h)} for t, h in zip(t_s, deg)])


def targets(pairs: Iterable[tuple[float, float]]) -> pd.DataFrame:
    """Target table from (t_s, heading_deg) pairs."""
    return table("target", [{"t_s": float(t), "heading_deg": float(h)} for t, h in pairs])


def make_log(
    *,
    config: ControllerConfig | None = None,
    path: str = "/data/run.bag",
    duration_s: float = 60.0,
    **tables: pd.DataFrame,
) -> MissionLog:
    """A real MissionLog from hand-built tables (the others empty); ``config`` is recorded as /uuvlab/config."""
    meta = LogMeta(
        path=path,
        format="ros1",
        sha256="ab" * 32,
        start_ns=0,
        end_ns=int(duration_s * 1e9),
        duration_s=duration_s,
        topics=(),
        message_count=sum(len(t) for t in tables.values()),
    )
    config_json = None if config is None else json.dumps({"controller": config.to_dict()})
    return MissionLog(meta, dict(tables), [], config_json, TopicMap(()))
