"""Closed-loop sweeps: ``resim_sweep(logs, grid)`` and the ``--sweep`` of the ``uuvlab resim`` verb.

A sweep re-simulates every log once per setting of the grid (``uuvlab.resim``: the
log's world, the what-if through the real controller) and scores each what-if into
the campaign store as a campaign of its own, one per setting, named
``"<campaign> resim <key>=<value>,..."``. The runs keep the keys and scoring
settings of the recorded campaign (its campaign.toml window and thresholds), so
``uuvlab compare "<campaign>" "<campaign> resim pid.kp=0.6"`` and the Campaign page
read a sweep like any scored campaign. The best setting is the one with the lowest
mean of the chosen figure over the runs (|mean| for the mean deviation).
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from uuvlab.errors import UsageError
from uuvlab.resim.cli import run as run_one

if TYPE_CHECKING:  # the registrar stays light: pandas, the store and the plan only when a sweep runs
    import pandas as pd

    from .plan import RunTask
    from .store import ResultStore

Grid = Mapping[str, Sequence[Any]] | Iterable[Mapping[str, Any]]


def grid_settings(grid: Grid) -> list[dict[str, Any]]:
    """A grid as its list of override dicts (a mapping of lists: their cartesian product)."""
    if isinstance(grid, Mapping):
        keys = list(grid)
        return [dict(zip(keys, values)) for values in itertools.product(*(grid[k] for k in keys))]
    return [dict(s) for s in grid]


def setting_name(setting: Mapping[str, Any]) -> str:
    """``pid.kp=0.6,pid.kd=0.1`` (values as ``repr`` would shorten them: 0.6, not 0.6000000000000001)."""
    return ",".join(f"{k}={_short(v)}" for k, v in setting.items()) or "recorded"


def _short(value: Any) -> str:
    return f"{value:.10g}" if isinstance(value, float) else str(value)


#: the most settings a sweep runs (the product of its axes): each is a closed-loop run per log,
#: about a second each; a grid above this is refused before any work (1e9 values ran out of memory)
MAX_SWEEP_SETTINGS = 10_000


def _axis(spec: str) -> list[float]:
    """One ``--sweep`` axis's values (``LO:HI:N`` or ``V1,V2,...``), finite and at most MAX_SWEEP_SETTINGS."""
    if ":" in spec:
        lo, hi, n = spec.split(":")
        count = int(n)
        if not 1 <= count <= MAX_SWEEP_SETTINGS:
            raise ValueError(f"N must be 1 to {MAX_SWEEP_SETTINGS}")
        a, b = float(lo), float(hi)
        values = [a] if count == 1 else [a + (b - a) * i / (count - 1) for i in range(count)]
    else:
        parts = spec.split(",")
        if len(parts) > MAX_SWEEP_SETTINGS:
            raise ValueError(f"more than {MAX_SWEEP_SETTINGS} values")
        values = [float(v) for v in parts]
    if not all(math.isfinite(v) for v in values):
        raise ValueError("values must be finite numbers (no nan or inf)")
    return values


def parse_sweep(items: Sequence[str]) -> dict[str, list[Any]]:
    """``["pid.kp=0.4:0.8:5", "pid.kd=0,0.1"]`` -> ``{"pid.kp": [0.4, 0.5, ...], "pid.kd": [0.0, 0.1]}``.

    Refused (UsageError, before any work): a malformed axis, a non-finite value, a key the
    controller config does not take, a grid of more than ``MAX_SWEEP_SETTINGS`` settings.
    """
    from uuvlab.cliargs import quoted

    grid: dict[str, list[Any]] = {}
    total = 1
    for item in items:
        key, sep, spec = item.partition("=")
        if not sep or not key.strip() or not spec.strip():
            raise UsageError(f"--sweep {quoted(item)}: expected KEY=LO:HI:N or KEY=V1,V2,...")
        try:
            values = _axis(spec)
        except ValueError as err:
            raise UsageError(f"--sweep {quoted(item)}: {quoted(str(err))[1:-1]}") from None
        total *= len(values)
        if total > MAX_SWEEP_SETTINGS:
            raise UsageError(f"--sweep: the grid has more than {MAX_SWEEP_SETTINGS} settings (their product)")
        grid[key.strip()] = values
    _check_keys(grid)
    return grid


def _check_keys(grid: Mapping[str, Sequence[Any]]) -> None:
    """Every swept key one the controller config takes, with its first value (a UsageError otherwise)."""
    from uuvlab.errors import ConfigError
    from uuvlab.onboard import ControllerConfig

    try:
        ControllerConfig().with_overrides({k: v[0] for k, v in grid.items() if v})
    except ConfigError as err:
        raise UsageError(f"--sweep: {err}") from None


def sweep_campaign(base: str, setting: Mapping[str, Any]) -> str:
    """The store campaign name of one setting of a sweep over campaign ``base``."""
    return f"{base} resim {setting_name(setting)}"


def resim_task(
    task: RunTask, settings: Sequence[Mapping[str, Any]], world: str, ensemble: int, seed: int | None
) -> list[dict[str, Any]]:
    """Re-simulate one log for every setting: one store result per setting, never an exception."""
    import json
    import time

    from uuvlab.logs import open_log
    from uuvlab.metrics.catalog import FIGURE_NAMES
    from uuvlab.resim.api import Baseline, resim

    from .runner import base_row, error_message

    out = []
    shared: Baseline | None = None
    try:
        log = open_log(task.path, cache=task.cache)
    except Exception as err:  # noqa: BLE001 - an unreadable log is stored as a failed run, the sweep goes on
        log, failure = None, err
    for setting in settings:
        row = base_row(task, sweep_campaign(task.campaign, setting))
        t0 = time.process_time()
        try:
            if log is None:
                raise failure
            row["sha256"] = log.meta.sha256
            result = resim(
                log, setting, world=world, ensemble=ensemble, seed=seed, settings=task.settings, reuse=shared
            )
            shared = Baseline.of(result)  # the world and the baseline are the same for every setting
        except Exception as err:  # noqa: BLE001 - one bad run must not stop the sweep; stored with its error
            row.setdefault("sha256", "unreadable:" + task.path)
            row.update(status="error", error=error_message(err, task.path), error_class=type(err).__name__)
            out.append({"status": "error", "row": row, "issues": []})
            continue
        d = result.whatif.score.to_dict()
        d["resim"] = {k: v for k, v in result.to_dict().items() if k not in ("figures", "world")}
        row.update({k: d[k] for k in FIGURE_NAMES})
        row.update(
            status="ok",
            error=None,
            error_class=None,
            log_format=log.meta.format,
            software_version=log.software_version,
            score_s=time.process_time() - t0,
            cpu_s=time.process_time() - t0,
            failures=list(result.whatif.score.failures),
            score_json=json.dumps(d, sort_keys=True, default=str),
        )
        band = result.band if result.credibility.verdict == "EXACT" else result.estimate_band
        out.append({"status": "ok", "row": row, "issues": [], "credibility": result.credibility.verdict, "band": band})
    return out


@dataclass(frozen=True, eq=False)
class SweepResult:
    """What a sweep stored: one row per (setting, run), the aggregate per setting, the best setting."""

    by: str
    runs: pd.DataFrame = field(repr=False)
    settings: pd.DataFrame = field(repr=False)
    best: dict[str, Any] | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {"by": self.by, "best": self.best, "settings": self.settings.to_dict(orient="records")}


def _mean_of(frame: pd.DataFrame, column: str) -> float:
    """Mean of a column over the runs (NaN when the column is absent or empty)."""
    if column not in frame or not len(frame):
        return float("nan")
    return float(frame[column].astype(float).mean())


def _aggregate(runs: pd.DataFrame, by: str) -> tuple[pd.DataFrame, dict[str, Any] | None]:
    """Per setting: runs, passed, credibility counts, mean of ``by``; the best by that mean."""
    import pandas as pd

    rows = []
    for campaign, group in runs.groupby("campaign", sort=False):
        ok = group[group["status"] == "ok"]
        # no run scored: the rows of failed runs hold no figure columns at all
        values = (ok[by] if by in ok else pd.Series([], dtype=float)).astype(float)
        score = values.abs().mean() if by == "mean_deviation_deg" else values.mean()
        rows.append(
            {
                "campaign": campaign,
                "setting": group["setting"].iloc[0],
                "runs": len(group),
                "scored": len(ok),
                "passed": int(ok["passed"].fillna(False).astype(bool).sum()),
                "exact": int((ok["credibility"] == "EXACT").sum()),
                f"mean_{by}": float(score) if len(ok) else float("nan"),
                # the ensemble band of the figure, averaged over the runs (NaN without an ensemble)
                f"band_{by}": (_mean_of(ok, f"band_lo_{by}"), _mean_of(ok, f"band_hi_{by}")),
            }
        )
    table = rank_settings(pd.DataFrame(rows), by)
    scored = table[table["scored"] > 0]
    if scored.empty:
        return table, None
    at = int(scored[f"mean_{by}"].to_numpy(dtype=float).argmin())
    best: dict[str, Any] = {str(k): v for k, v in scored.iloc[at].to_dict().items()}
    return table, best


def rank_settings(table: pd.DataFrame, by: str) -> pd.DataFrame:
    """``table`` with ``rank`` (1: the lowest mean of ``by``) and ``tied`` (the ranks whose bands overlap
    this setting's: the sweep cannot tell them apart, so a better rank among them is no evidence)."""
    if table.empty:
        return table.assign(rank=[], tied=[])
    means = table[f"mean_{by}"].to_numpy(dtype=float)
    order = sorted(range(len(table)), key=lambda i: (not means[i] == means[i], means[i]))
    rank = [0] * len(table)
    for r, i in enumerate(order):
        rank[i] = r + 1
    bands = list(table[f"band_{by}"])
    tied = []
    for i, (lo, hi) in enumerate(bands):
        others = [
            rank[j]
            for j, (lo2, hi2) in enumerate(bands)
            if j != i and lo == lo and lo2 == lo2 and lo <= hi2 and lo2 <= hi
        ]
        tied.append(",".join(str(r) for r in sorted(others)))
    return table.assign(rank=rank, tied=tied)


def resim_sweep(
    logs: Sequence[str],
    grid: Grid,
    *,
    store: ResultStore,
    campaign: str | None = None,
    world: str = "auto",
    ensemble: int = 0,
    seed: int | None = None,
    by: str = "std_deviation_deg",
    workers: int = 0,
) -> SweepResult:
    """Re-simulate every log of ``logs`` (files or campaign folders) once per setting of ``grid``
    and store each what-if's score in ``store`` as campaign ``"<campaign> resim <setting>"``.

    ``grid``: ``{"pid.kp": [0.4, 0.6]}`` (cartesian product) or a list of override dicts.
    ``workers`` > 0 re-simulates the logs in that many processes. ``by``: the figure the
    best setting is chosen by (lowest mean over the runs).
    """
    from datetime import UTC, datetime

    import pandas as pd

    from uuvlab.metrics.catalog import FIGURE_NAMES

    from .plan import plan_campaign

    if by not in FIGURE_NAMES:
        raise UsageError(f"--by {by!r}: not a figure (e.g. std_deviation_deg, max_abs_deviation_deg)")
    settings = grid_settings(grid)
    if not settings:
        raise UsageError("the sweep grid is empty")
    tasks = plan_campaign(list(logs), campaign)
    # With more workers than logs, each log's settings are split between workers (each simulates
    # that log's baseline once for its share): a one-log sweep uses every worker too.
    per_log = max(1, min(len(settings), -(-workers // len(tasks)))) if workers > 0 else 1
    shares = [settings[i::per_log] for i in range(per_log)]
    jobs = [(task, share) for task in tasks for share in shares]
    records = []
    for results, share in _each(jobs, world, ensemble, seed, workers):
        for setting, res in zip(share, results):
            res["row"]["scored_at"] = datetime.now(UTC).replace(tzinfo=None)
            store.write_run(res["row"], res["issues"])
            band = res.get("band") or {}
            records.append(
                {
                    **res["row"],
                    "setting": setting_name(setting),
                    "credibility": res.get("credibility"),
                    **{f"band_lo_{k}": lo for k, (lo, _hi) in band.items()},
                    **{f"band_hi_{k}": hi for k, (_lo, hi) in band.items()},
                }
            )
    runs = pd.DataFrame(records)
    table, best = _aggregate(runs, by)
    return SweepResult(by, runs, table, best)


def _each(
    jobs: Sequence[tuple[RunTask, list[dict[str, Any]]]],
    world: str,
    ensemble: int,
    seed: int | None,
    workers: int,
) -> Iterable[tuple[list[dict[str, Any]], list[dict[str, Any]]]]:
    """(results, settings) per (log, share of the settings), here or in ``workers`` spawned processes."""
    if workers <= 0:
        for task, share in jobs:
            yield resim_task(task, share, world, ensemble, seed), share
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = [(pool.submit(resim_task, t, share, world, ensemble, seed), share) for t, share in jobs]
        for future, share in futures:
            yield future.result(), share


def print_sweep(result: SweepResult, out: TextIO) -> None:
    """One line per setting, then the best and how to compare it."""
    key = f"mean_{result.by}"
    out.write(f"{'setting':<40} {'runs':>5} {'passed':>6} {'EXACT':>6} {key:>26} {'rank':>4}  tied (bands overlap)\n")
    for row in result.settings.to_dict(orient="records"):
        tie = f"  = rank {row['tied']}" if row.get("tied") else ""
        out.write(
            f"{row['setting']:<40} {row['runs']:>5} {row['passed']:>6} {row['exact']:>6} {row[key]:>26.4f} "
            f"{row.get('rank', 0):>4}{tie}\n"
        )
    if result.best is None:
        out.write("best: none (no run could be re-simulated)\n")
        return
    base = result.best["campaign"].split(" resim ")[0]
    lo, hi = result.best[f"band_{result.by}"]
    band = f", ensemble band [{lo:.4f}, {hi:.4f}]" if lo == lo else ""
    tie = f"; tied with rank {result.best['tied']} (bands overlap)" if result.best.get("tied") else ""
    out.write(f"best by {result.by}: {result.best['setting']} ({result.best[key]:.4f}{band}{tie})\n")
    out.write(f'compare: uuvlab compare "{base}" "{result.best["campaign"]}"\n')


def _cmd_resim(args: argparse.Namespace, out: TextIO | None = None) -> int:
    if not args.sweep:
        return run_one(args, out)
    from .store import ResultStore

    out = out or sys.stdout
    if args.overrides or args.out or args.config:
        raise UsageError("--sweep takes no --set, --config or --out (each setting is its own campaign)")
    if args.topic_map or args.target_deg:  # a sweep reads its logs as the recorded campaign did
        raise UsageError("--sweep takes no --topic-map or --target-deg (give them in the logs' campaign.toml)")
    from uuvlab.cliargs import OutputGuard

    from .check_cli import input_guard

    guard = input_guard(args.logs)
    guard.check("--db", args.db)
    OutputGuard(guard.files, guard.folders, Path(args.db).resolve()).check("--json", args.json)
    grid = parse_sweep(args.sweep)
    with ResultStore(args.db) as store:
        result = resim_sweep(
            args.logs,
            grid,
            store=store,
            campaign=args.campaign,
            world=args.world,
            ensemble=args.ensemble,
            seed=args.seed,
            by=args.by,
            workers=args.workers,
        )
    print_sweep(result, out)
    if args.json:
        from uuvlab.atomic import write_json_atomic

        write_json_atomic(args.json, result.to_dict(), indent=2, sort_keys=False)
    return 0


def add_sweep(p: argparse.ArgumentParser) -> None:
    """Add ``--sweep`` and its options to the ``resim`` verb's parser (``uuvlab.resim.cli.register``).

    The verb then runs a sweep into the store when ``--sweep`` is given, else the one re-simulation.
    """
    from .store import DEFAULT_DB

    p.add_argument(
        "--sweep",
        action="append",
        default=[],
        metavar="KEY=LO:HI:N",
        help="sweep a key over N values from LO to HI (or KEY=V1,V2,...); repeatable: the grid is their product",
    )
    p.add_argument("--db", default=DEFAULT_DB, help=f"results database of --sweep (default ./{DEFAULT_DB})")
    p.add_argument("--campaign", help="campaign the sweep is named after (default: campaign.toml's name)")
    p.add_argument("--by", default="std_deviation_deg", help="figure the best setting is chosen by (lowest mean)")
    p.add_argument("--workers", type=int, default=0, help="processes re-simulating logs in parallel (default 0: here)")
    p.set_defaults(handler=_cmd_resim)
