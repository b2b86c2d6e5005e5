"""replay / rerun / compare / sweep: the replay engine's entry points."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from uuvlab.gcpause import no_gc
from uuvlab.onboard import ControllerConfig

from .comparison import (
    SIGNALS,
    SignalComparison,
    align,
    compare_signal,
    recorded_signal,
    tolerance_for,
    verdict_of,
)
from .engine import LogTimes, log_name, outputs_to_frames, prepare, resolve_config, run_events
from .events import RANGE, TARGET, EventStream, Order
from .result import ReplayResult

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog

_TABLE_ORDER = {"plan": 0, "control": 1, "thrusters": 2}


def _describer(stream: EventStream) -> Callable[[int], str]:
    """Input seq -> a readable line (what, value, stamp); built on the first divergence only."""
    cache: dict[int, str] = {}

    def describe(seq: int) -> str:
        if not cache:
            for kind, stamp, probe, value, _lo, _hi, src in stream.events:
                what = (
                    f"sonar {probe} {value!r} m"
                    if kind == RANGE
                    else (f"target {value!r} deg" if kind == TARGET else f"compass {value!r} deg")
                )
                cache[src] = f"{what} stamped {stamp} ns (seq {src})"
        return cache.get(seq, f"input seq {seq}")

    return describe


@dataclass(frozen=True, eq=False)
class Rerun:
    """Re-run outputs of a log, before any comparison: what the replay loop makes."""

    stream: EventStream
    config: ControllerConfig
    config_source: str
    recorded_config: ControllerConfig | None
    plan: pd.DataFrame
    control: pd.DataFrame
    thrusters: pd.DataFrame


def rerun(
    log: MissionLog,
    config: ControllerConfig | None = None,
    overrides: Mapping[str, Any] | None = None,
    *,
    order: Order = "auto",
) -> Rerun:
    """Re-run the onboard controller on ``log``'s recorded inputs (no comparison).

    Arguments as for ``replay``. Raises ``ReplayError`` when the log lacks sonar
    or compass data.
    """
    stream = prepare(log, order)
    used, recorded_cfg, source = resolve_config(log, config, overrides)
    return _rerun_with(log, stream, used, recorded_cfg, source, LogTimes.of(log))


def _rerun_with(
    log: MissionLog,
    stream: EventStream,
    used: ControllerConfig,
    recorded_cfg: ControllerConfig | None,
    source: str,
    log_times: LogTimes,
) -> Rerun:
    with no_gc():
        out = run_events(used, stream)
        plan, control, thrusters = outputs_to_frames(out, int(log.meta.start_ns), log_times)
        del out
    return Rerun(stream, used, source, recorded_cfg, plan, control, thrusters)


def replay(
    log: MissionLog,
    config: ControllerConfig | None = None,
    overrides: Mapping[str, Any] | None = None,
    *,
    order: Order = "auto",
    tolerances: Mapping[str, float] | None = None,
) -> ReplayResult:
    """Re-run the onboard controller on ``log``'s recorded inputs and compare.

    ``config`` replaces the recorded config; ``overrides`` (``{"pid.kp": 0.6}``)
    change single keys of whichever config is used. ``order``: ``"auto"``
    follows the recorded causal links when the log has them, else log time;
    ``"links"`` / ``"log"`` force one. ``tolerances``: absolute tolerance per
    signal (``"yaw_moment_nm"``, ``"control.error_deg"`` or ``"*"``), exact by
    default. Raises ``ReplayError`` when the log lacks sonar or compass data.
    """
    return compare(log, rerun(log, config, overrides, order=order), tolerances)


def compare(log: MissionLog, run: Rerun, tolerances: Mapping[str, float] | None = None) -> ReplayResult:
    """Compare a re-run with the outputs recorded in ``log``."""
    return _compare(
        log,
        run.stream,
        run.config,
        run.recorded_config,
        run.config_source,
        run.plan,
        run.control,
        run.thrusters,
        tolerances or {},
    )


def _compare(
    log: MissionLog,
    stream: EventStream,
    used: ControllerConfig,
    recorded_cfg: ControllerConfig | None,
    source: str,
    plan: pd.DataFrame,
    control: pd.DataFrame,
    thrusters: pd.DataFrame,
    tolerances: Mapping[str, float],
) -> ReplayResult:
    describe = _describer(stream)
    reruns = {"plan": plan, "control": control, "thrusters": thrusters}
    recorded = {"plan": log.plan, "control": log.control, "thrusters": log.thrusters}
    recorded_any = any(len(df) for df in recorded.values())
    signals: list[SignalComparison] = []
    unmatched: dict[str, tuple[int, int]] = {}
    aligned: dict[str, pd.DataFrame] = {}
    for table, names in SIGNALS.items():
        if len(recorded[table]) == 0:
            aligned[table] = pd.DataFrame()
            unmatched[table] = (0, 0)
            continue
        a = align(recorded[table], reruns[table], table)
        aligned[table] = a
        side = a["_side"]
        unmatched[table] = (int((side == "recorded").sum()), int((side == "rerun").sum()))
        both = a[side == "both"]
        for name in names:
            if not recorded_signal(recorded[table], table, name):
                continue  # a link added to the messages after this log was recorded: nothing to compare
            signals.append(compare_signal(both, table, name, tolerance_for(tolerances, table, name), describe))
    firsts = [s.first_divergence for s in signals if s.first_divergence is not None]
    first = min(firsts, key=lambda d: (d.t_s, _TABLE_ORDER[d.table])) if firsts else None
    verdict = verdict_of(signals, unmatched, recorded_any)
    return ReplayResult(
        log_name(log),
        verdict,
        stream.order,
        stream.links_used,
        stream.order_differences,
        len(stream.events),
        used,
        source,
        recorded_cfg,
        tuple(signals),
        unmatched,
        first,
        plan,
        control,
        thrusters,
        aligned,
    )


Grid = Mapping[str, Sequence[Any]] | Iterable[Mapping[str, Any]]


def _settings(grid: Grid) -> list[dict[str, Any]]:
    """A grid as its list of override dicts (a mapping of lists: their cartesian product)."""
    if isinstance(grid, Mapping):
        keys = list(grid)
        return [dict(zip(keys, values)) for values in itertools.product(*(grid[k] for k in keys))]
    return [dict(s) for s in grid]


def sweep(
    log: MissionLog, grid: Grid, *, config: ControllerConfig | None = None, order: Order = "auto"
) -> pd.DataFrame:
    """Re-run ``log`` once per setting of ``grid`` and return one row per setting.

    ``grid`` is ``{"pid.kp": [0.4, 0.53, 0.6]}`` (the cartesian product of the
    lists) or a list of override dicts. Columns: the overrides, the verdict,
    the first divergence time, and what the re-run commands look like
    (|yaw moment| max and RMS, saturation share, mean |alpha3|, RMS change of
    the yaw moment against the recorded one). The log's inputs are decoded
    and ordered once for the whole sweep.
    """
    stream = prepare(log, order)
    log_times = LogTimes.of(log)
    rows = []
    for setting in _settings(grid):
        used, recorded_cfg, source = resolve_config(log, config, setting)
        run = _rerun_with(log, stream, used, recorded_cfg, source, log_times)
        result = compare(log, run)
        plan, control, thrusters = run.plan, run.control, run.thrusters
        yaw = control["yaw_moment_nm"].to_numpy(np.float64)
        row: dict[str, Any] = dict(setting)
        row.update(
            {
                "verdict": result.verdict,
                "first_divergence_t_s": None if result.first_divergence is None else result.first_divergence.t_s,
                "max_abs_yaw_moment_nm": float(np.abs(yaw).max()) if len(yaw) else float("nan"),
                "rms_yaw_moment_nm": float(np.sqrt(np.mean(yaw**2))) if len(yaw) else float("nan"),
                "saturation_share": float(thrusters["saturated"].mean()) if len(thrusters) else float("nan"),
                "mean_abs_alpha3_deg": float(plan["alpha3_deg"].abs().mean()) if len(plan) else float("nan"),
            }
        )
        try:
            row["rms_yaw_change_nm"] = result.signal("control.yaw_moment_nm").rms_diff
        except KeyError:
            row["rms_yaw_change_nm"] = float("nan")
        rows.append(row)
    return pd.DataFrame(rows)
