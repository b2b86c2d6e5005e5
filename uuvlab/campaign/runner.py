"""Campaign scoring: the runs of a plan through Dask, results into the DuckDB store.

Runs are scored by Dask workers (local worker processes bound to 127.0.0.1
by default, or an existing cluster given by its scheduler address); each
worker returns a plain result dict, and only this process writes the store,
one transaction per run. A run whose sha256, scoring config hash and code
version are already in the store is skipped (hashing is done by the worker,
before the log is parsed). A run that cannot be opened or scored is stored
with status ``error`` and its message; the campaign goes on. What a campaign
is (folders, globs, ``campaign.toml``) is ``uuvlab.campaign.plan``.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from typing import TYPE_CHECKING, Any, NoReturn

from uuvlab.metrics.catalog import FIGURE_NAMES
from uuvlab.onboard import __version__ as CODE_VERSION

from .plan import RunTask, find_runs, plan_campaign, read_campaign_toml

if TYPE_CHECKING:
    from tqdm import tqdm

    from uuvlab.logs.model import MissionLog

    from .store import ResultStore

__all__ = [
    "CODE_VERSION",
    "CampaignResult",
    "RunTask",
    "find_runs",
    "plan_campaign",
    "read_campaign_toml",
    "run_campaign",
    "score_task",
]


def _base_row(task: RunTask) -> dict[str, Any]:
    """The ``runs`` columns known before the log is touched (the task's own)."""
    return {
        "campaign": task.campaign,
        "config_hash": task.config_hash,
        "code_version": CODE_VERSION,
        "run_key": task.run_key,
        "path": task.path,
        "case_name": task.case,
        "target_deg": task.target_deg,
        "expected": task.expected,
    }


def _error(row: dict[str, Any], text: str, issues: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    """The result of a run that could not be scored: stored with its error, the campaign goes on."""
    row.update(status="error", error=text)
    return {"status": "error", "row": row, "issues": issues or []}


def score_task(task: RunTask) -> dict[str, Any]:
    """Score one run (runs in a Dask worker): a result dict, never an exception.

    ``status`` is ``ok``, ``error`` (with ``error``) or ``skipped`` (already in
    the store). ``row`` is the ``runs`` row, ``issues`` the log's issues.
    """
    from uuvlab.errors import UuvlabError
    from uuvlab.logs import open_log, sha256_of  # in the worker: the log layer is the heavy import
    from uuvlab.metrics.score import score_run

    row = _base_row(task)
    cpu0 = time.process_time()
    t_hash = time.perf_counter()
    try:
        # remember=: with the cache on, open_log below finds this digest instead of hashing again.
        row["sha256"] = sha256_of(task.path, remember=task.cache)
        row["hash_s"] = time.perf_counter() - t_hash
    except Exception as err:  # noqa: BLE001 - an unreadable file is recorded like any failing run
        row["sha256"] = "unreadable:" + task.path
        return _error(row, str(err))
    if row["sha256"] in task.known_sha256:
        return {"status": "skipped", "row": row, "issues": []}
    issues: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    try:
        log = open_log(task.path, cache=task.cache)
        t1 = time.perf_counter()
        row["read_s"] = t1 - t0
        row.update(_log_columns(log))
        issues = [{"code": i.code, "message": i.message, "topic": i.topic} for i in log.issues]
        score = score_run(log, settings=task.settings)
        row["score_s"] = time.perf_counter() - t1
        row["cpu_s"] = time.process_time() - cpu0
    except Exception as err:  # noqa: BLE001 - one bad run must not stop the campaign; recorded with its error
        return _error(row, str(err) if isinstance(err, UuvlabError) else f"{type(err).__name__}: {err}", issues)
    d = score.to_dict()
    row.update({k: d[k] for k in FIGURE_NAMES})
    row.update(
        status="ok",
        error=None,
        failures=list(score.failures),
        score_json=json.dumps(d, sort_keys=True, allow_nan=False),
    )
    return {"status": "ok", "row": row, "issues": issues}


def _log_columns(log: MissionLog) -> dict[str, Any]:
    """The ``runs`` columns that describe the log itself: format, versions, config hash."""
    return {
        "log_format": log.meta.format,
        "software_version": log.software_version,
        "controller_config_hash": _controller_hash(log),
    }


def _controller_hash(log: MissionLog) -> str | None:
    """sha256 (16 hex digits) of the recorded controller config's canonical JSON; None without one."""
    cfg = log.controller_config()
    if cfg is None:
        return None
    text = json.dumps(cfg.to_dict(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass
class CampaignResult:
    """What a campaign run did: counts and the result dicts (skipped ones included)."""

    scored: int = 0
    skipped: int = 0
    failed: int = 0
    results: list[dict[str, Any]] = field(default_factory=list)


def _with_known(tasks: Sequence[RunTask], store: ResultStore, rescore: bool) -> list[RunTask]:
    """The tasks, each with the digests already stored under its keys (one query per key)."""
    keyed = []
    known_cache: dict[tuple[str, str], frozenset[str]] = {}
    for task in tasks:
        k = (task.campaign, task.config_hash)
        if k not in known_cache:
            known_cache[k] = frozenset() if rescore else frozenset(store.scored_sha256s(*k, CODE_VERSION))
        keyed.append(replace(task, known_sha256=known_cache[k]))
    return keyed


def run_campaign(
    tasks: Sequence[RunTask],
    store: ResultStore,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    rescore: bool = False,
    on_result: Callable[[dict[str, Any]], None] | None = None,
) -> CampaignResult:
    """Score ``tasks`` and write each result to ``store`` (a ``ResultStore``) as it arrives.

    ``scheduler`` (``tcp://host:port``) uses an existing Dask cluster;
    otherwise a local cluster of ``workers`` processes (default: the CPU
    count) bound to 127.0.0.1 is started and stopped. ``workers=0`` scores in
    this process without Dask (debugging). ``rescore`` ignores the store.
    Local worker processes are spawned: a script calling this needs the
    usual ``if __name__ == "__main__":`` guard.
    """
    keyed = _with_known(tasks, store, rescore)
    result = CampaignResult()

    def take(res: dict[str, Any]) -> None:
        if res["status"] == "skipped":
            result.skipped += 1
        else:
            res["row"]["scored_at"] = datetime.now(UTC).replace(tzinfo=None)
            store.write_run(res["row"], res["issues"])
            if res["status"] == "ok":
                result.scored += 1
            else:
                result.failed += 1
        result.results.append(res)
        if on_result is not None:
            on_result(res)

    from tqdm import tqdm

    # disable=None: a bar only when stderr is a terminal, never in pipes and log files.
    bar = tqdm(total=len(keyed), unit="run", disable=None if progress else True, dynamic_ncols=True)
    try:
        if workers == 0 and scheduler is None:
            for task in keyed:
                take(score_task(task))
                bar.update(1)
        else:
            _run_dask(keyed, workers, scheduler, take, bar)
    finally:
        bar.close()
    return result


def _run_dask(
    tasks: Sequence[RunTask],
    workers: int | None,
    scheduler: str | None,
    take: Callable[[dict[str, Any]], None],
    bar: tqdm[NoReturn],
) -> None:
    """Score the tasks on a Dask cluster (the given scheduler, else a local one), results to ``take``."""
    import logging

    from distributed import Client, LocalCluster, as_completed

    from uuvlab.errors import UsageError

    cluster: LocalCluster | None = None
    try:
        if scheduler:
            client = Client(scheduler, timeout="10s")  # type: ignore[no-untyped-call]  # distributed has no annotations
        else:
            n = workers or os.cpu_count() or 1
            cluster = LocalCluster(  # type: ignore[no-untyped-call]  # distributed has no annotations
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
            client = Client(cluster)  # type: ignore[no-untyped-call]  # distributed has no annotations
    except (OSError, TimeoutError) as err:
        if cluster is not None:
            cluster.close()
        raise UsageError(f"cannot reach the Dask scheduler {scheduler or 'local'}: {err}") from err
    try:
        futures = client.map(score_task, list(tasks), pure=False)
        by_future = dict(zip(futures, tasks))
        for fut in as_completed(futures):  # type: ignore[no-untyped-call]  # distributed has no annotations
            task = by_future[fut]
            try:
                res = fut.result()
            except Exception as err:  # noqa: BLE001 - a worker that died (killed, out of memory): record, go on
                row = {**_base_row(task), "sha256": "unscored:" + task.path}
                res = _error(row, f"worker failed: {type(err).__name__}: {err}")
            take(res)
            bar.update(1)
            fut.release()
    finally:
        client.close()  # type: ignore[no-untyped-call]  # distributed has no annotations
        if cluster is not None:
            cluster.close()
