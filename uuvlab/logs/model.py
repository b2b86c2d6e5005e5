"""The typed log contract: ``MissionLog`` (its tables are those of ``columns.py``),
``LogMeta`` and ``TopicInfo``.

Every consumer (replay, metrics, campaign, plots, the dashboard) is typed with
``MissionLog``; a reader builds one once and nothing mutates it afterwards. A
view with some tables replaced (the commanded headings scored as compass
readings, a re-simulated run) is a new ``MissionLog`` from ``with_tables``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from . import columns
from .issues import LogIssue
from .topicmap import TopicMap

if TYPE_CHECKING:
    from uuvlab.onboard import ControllerConfig


def column_dtype(name: str) -> str:
    """The dtype of a MissionLog column: int64 stamps/seq, bool flags, str labels, float64 values."""
    if name.endswith("_ns") or name == "seq":
        return "int64"
    if name in columns.STR_COLUMNS:
        return "str"
    if name in columns.BOOL_COLUMNS:
        return "bool"
    return "float64"


def empty_table(table: str) -> pd.DataFrame:
    """An empty table with the columns and dtypes of ``columns.TABLES[table]``."""
    return pd.DataFrame({c: pd.Series([], dtype=column_dtype(c)) for c in columns.TABLES[table]})


def empty_modes() -> pd.DataFrame:
    """The flight-mode table of a log that records none: ``t_s``, ``stamp_ns``, ``mode``, ``code``, no rows."""
    return pd.DataFrame({"t_s": [], "stamp_ns": [], "mode": [], "code": []}).astype(
        {"t_s": "float64", "stamp_ns": "int64", "mode": "str", "code": "float64"}
    )


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a log: name, type, messages read and mean rate over its span."""

    name: str
    msgtype: str
    count: int
    rate_hz: float


@dataclass(frozen=True)
class LogMeta:
    """What a log is: where, which format, its digest, time span and topics."""

    path: str
    format: str
    sha256: str
    start_ns: int
    end_ns: int
    duration_s: float
    topics: tuple[TopicInfo, ...]
    message_count: int
    #: the axis of every t_s / stamp_ns: "header" (header stamps, on the recorder's clock) or "log_time"
    #: (some topics' stamps shifted or replaced by log time: ``time_note`` says which; ``uuvlab.logs.ingest.timebase``)
    time_base: str = "header"
    time_note: str = ""
    #: what the thrusters table's values are (``uuvlab.logs.units.THRUST_UNITS``): "N" (uuvlab's own thrusts),
    #: "normalised" (commands in [-1, 1]), "pwm_us" (PWM pulse widths), "unknown"; from the map's
    #: ``unit``, else the reader, else the type
    thrust_unit: str = "N"


@dataclass(frozen=True)
class RecordedConfig:
    """What a log's /uuvlab/config says: the controller config and software version, with
    the issues found reading it (part of reading the log, never found later)."""

    controller: ControllerConfig | None
    software_version: str | None
    issues: tuple[LogIssue, ...]


def read_config(config_json: str | None) -> RecordedConfig:
    """Parse the /uuvlab/config JSON; anything unusable becomes a ``config`` issue, not an error."""
    if config_json is None:
        return RecordedConfig(None, None, ())
    from uuvlab.errors import UuvlabError
    from uuvlab.onboard import ControllerConfig

    try:
        doc = json.loads(config_json)
    except ValueError as err:
        return RecordedConfig(None, None, (LogIssue("config", f"/uuvlab/config is not valid JSON: {err}"),))
    if not isinstance(doc, dict):
        return RecordedConfig(None, None, (LogIssue("config", "/uuvlab/config is not a JSON object"),))
    sv = doc.get("software_version")
    version = str(sv) if sv is not None else None
    ctl = doc.get("controller")
    if ctl is None:
        return RecordedConfig(None, version, (LogIssue("config", '/uuvlab/config has no "controller" key'),))
    try:
        return RecordedConfig(ControllerConfig.from_dict(ctl), version, ())
    except (UuvlabError, TypeError, ValueError, KeyError, AttributeError) as err:
        issue = LogIssue("config", f"recorded controller config unusable: {err}")
        return RecordedConfig(None, version, (issue,))


#: A target heading given by the user, not read from the log: (t_s from the log's start, heading deg)
#: steps in time order; a fixed target is one step at 0.
TargetSchedule = tuple[tuple[float, float], ...]


def target_option(text: str | None) -> TargetSchedule | None:
    """``--target-deg`` as the verbs (score, resim, report) take it; None when it is not given.

    A bad value is a ``UsageError`` naming the option (one line, exit status 2).
    """
    if text is None:
        return None
    from uuvlab.errors import UsageError

    try:
        return parse_target(text)
    except ValueError as err:
        raise UsageError(f"--target-deg: {err}") from None


def parse_target(value: object) -> TargetSchedule:
    """A fixed target or a schedule from a number, a list of ``[t_s, deg]`` pairs, or a text.

    Text: ``"45"`` (fixed) or ``"0:45,60:90"`` (45 deg from t = 0 s, 90 deg
    from 60 s). Raises ValueError saying what is wrong.
    """
    if isinstance(value, str):
        text = value.strip()
        if ":" not in text:
            return parse_target(_number(text))
        pairs = [part.split(":") for part in text.split(",") if part.strip()]
        if any(len(p) != 2 for p in pairs):
            raise ValueError(f"expected DEG or T:DEG,T:DEG..., got {value!r}")
        return parse_target([[_number(a), _number(b)] for a, b in pairs])
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return parse_target([[0.0, value]])
    if not isinstance(value, (list, tuple)) or not value:
        raise ValueError(f"expected a heading in deg or a list of [t_s, deg] pairs, got {value!r}")
    steps: list[tuple[float, float]] = []
    for pair in value:
        ok = isinstance(pair, (list, tuple)) and len(pair) == 2
        nums = ok and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in pair)
        if not nums or not all(math.isfinite(float(x)) for x in pair):
            raise ValueError(f"each step must be [t_s, deg] with finite numbers, got {pair!r}")
        steps.append((float(pair[0]), float(pair[1])))
    times = [t for t, _ in steps]
    if times != sorted(times) or len(set(times)) != len(times) or times[0] < 0:
        raise ValueError(f"the steps' times must start at >= 0 and increase, got {times}")
    return tuple(steps)


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"not a number: {text!r}") from None


def describe_target(schedule: TargetSchedule) -> str:
    """The schedule in words: ``fixed 45 deg`` or ``45 deg from 0 s, 90 deg from 60 s``."""
    if len(schedule) == 1 and schedule[0][0] == 0.0:
        return f"fixed {schedule[0][1]:g} deg"
    return ", ".join(f"{d:g} deg from {t:g} s" for t, d in schedule)


class MissionLog:
    """The signals of one log (DataFrames of ``columns.TABLES``), its metadata and issues."""

    ranges: pd.DataFrame
    heading: pd.DataFrame
    target: pd.DataFrame
    plan: pd.DataFrame
    control: pd.DataFrame
    thrusters: pd.DataFrame
    ground_truth: pd.DataFrame
    #: reads the log's flight-mode table from its file when ``modes`` is first asked. ``open_log``
    #: sets it (``uuvlab.logs.ardulog.modes_table``: the ArduPilot formats' modes; other formats'
    #: none), so this contract imports no reader; None (a log built in memory): no modes.
    modes_reader: Callable[[MissionLog], pd.DataFrame] | None = None

    def __init__(
        self,
        meta: LogMeta,
        tables: dict[str, pd.DataFrame],
        issues: list[LogIssue],
        config_json: str | None,
        signal_map: TopicMap,
        target_origin: str = "log",
    ) -> None:
        self.meta = meta
        #: where the target table comes from: "log" (its topic) or "given: <schedule in words>"
        self.target_origin = target_origin
        for name in columns.TABLES:
            setattr(self, name, tables[name] if name in tables else empty_table(name))
        self.config_json = config_json
        self.signal_map = signal_map
        recorded = read_config(config_json)
        self._config = recorded.controller
        self.software_version = recorded.software_version
        self.issues: list[LogIssue] = list(issues) + [i for i in recorded.issues if i not in issues]

    @property
    def tables(self) -> dict[str, pd.DataFrame]:
        """Every signal table by name."""
        return {name: getattr(self, name) for name in columns.TABLES}

    @property
    def modes(self) -> pd.DataFrame:
        """Flight-mode changes (ArduPilot logs: ``t_s`` on this log's axis, ``stamp_ns``, ``mode``, ``code``;
        empty for other logs), read from the file when first asked (by ``modes_reader``)."""
        if "_modes" not in self.__dict__:
            self._modes = empty_modes() if self.modes_reader is None else self.modes_reader(self)
        return self._modes

    @property
    def thrust_unit(self) -> str:
        """The unit of the thrusters table's values (``LogMeta.thrust_unit``: N, normalised, pwm_us, unknown)."""
        return self.meta.thrust_unit

    @property
    def thrust_in_newtons(self) -> bool:
        """Whether the thrusters table holds thrusts in newtons: what a what-if in newtons (resim) needs."""
        return self.meta.thrust_unit == "N"

    def controller_config(self) -> ControllerConfig | None:
        """The recorded ``ControllerConfig``, or None (absent or unusable: an issue says why)."""
        return self._config

    def with_tables(self, **tables: pd.DataFrame) -> MissionLog:
        """A new MissionLog with the named tables replaced (meta, config and issues kept)."""
        unknown = set(tables) - set(columns.TABLES)
        if unknown:
            raise ValueError(f"not MissionLog tables: {sorted(unknown)}")
        log = MissionLog(
            self.meta, {**self.tables, **tables}, self.issues, self.config_json, self.signal_map, self.target_origin
        )
        log.modes_reader = self.modes_reader
        return log

    def with_target(self, schedule: TargetSchedule) -> MissionLog:
        """A new MissionLog whose target table is ``schedule`` (a user's target for a log without one)."""
        t = np.asarray([s for s, _ in schedule], dtype=float)
        stamps = self.meta.start_ns + np.round(t * 1e9).astype(np.int64)
        table = pd.DataFrame(
            {
                "t_s": t,
                "stamp_ns": stamps,
                "log_time_ns": stamps,
                "seq": np.full(len(t), -1, dtype=np.int64),  # given, not a message of the file
                "heading_deg": np.asarray([d for _, d in schedule], dtype=float),
            }
        )
        log = self.with_tables(target=table)
        log.target_origin = "given: " + describe_target(schedule)
        return log

    def __repr__(self) -> str:
        m = self.meta
        return (
            f"MissionLog({m.path!r}, {m.format}, {m.duration_s:.1f} s, {m.message_count} messages, "
            f"{len(self.issues)} issues)"
        )
