"""Small MissionLog stand-ins built by hand (duck typing of uuvlab.logs' MissionLog)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from uuvlab.logs.columns import TABLES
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


def targets(pairs: Iterable[tuple]) -> pd.DataFrame:
    """Target table from (t_s, heading_deg) pairs."""
    return table("target", [{"t_s": float(t), "heading_deg": float(h)} for t, h in pairs])


@dataclass(frozen=True)
class Meta:
    path: str = "/data/run.bag"
    sha256: str = "ab" * 32
    duration_s: float | None = None
    format: str = "ros1"
    start_ns: int = 0


@dataclass(frozen=True)
class FakeLog:
    heading: pd.DataFrame = field(default_factory=lambda: table("heading"))
    target: pd.DataFrame = field(default_factory=lambda: table("target"))
    plan: pd.DataFrame = field(default_factory=lambda: table("plan"))
    control: pd.DataFrame = field(default_factory=lambda: table("control"))
    thrusters: pd.DataFrame = field(default_factory=lambda: table("thrusters"))
    ranges: pd.DataFrame = field(default_factory=lambda: table("ranges"))
    ground_truth: pd.DataFrame = field(default_factory=lambda: table("ground_truth"))
    meta: Meta = field(default_factory=Meta)
    issues: tuple = ()
    config_json: str | None = None
    software_version: str | None = None
    config: ControllerConfig | None = None

    def controller_config(self) -> ControllerConfig | None:
        return self.config
