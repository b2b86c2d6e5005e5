"""Campaign scoring: the runs of a plan through Dask, results into the DuckDB store.

Runs are scored by Dask workers (local worker processes bound to 127.0.0.1
by default, or an existing cluster given by its scheduler address); each
worker returns a plain result dict, and only this process writes the store,
one transaction per run. A run whose sha256, scoring config hash and code
version are already in the store is skipped (hashing is done by the worker,
before the log is parsed; the digest is handed to ``open_log``, so the file
is hashed once). A run that cannot be opened or scored is stored
with status ``error`` and its message; the campaign goes on. What a campaign
is (folders, globs, ``campaign.toml``) is ``uuvlab.campaign.plan``.

Runs are keyed by campaign and run key (the log's path relative to the
folder scored), so two paths holding the same bytes are two runs. A run is
skipped when the store holds its key with the sha256 its file has now
(computed from the file by the worker, never remembered).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from uuvlab.metrics.catalog import FIGURE_NAMES
from uuvlab.onboard import __version__ as CODE_VERSION

from .errors import WorkerError
from .plan import RunTask, find_runs, plan_campaign, read_campaign_toml
from .verdict import NOT_EVALUATED_STATUS, status_of

if TYPE_CHECKING:
    from tqdm import tqdm

    from uuvlab.logs.model import MissionLog
    from uuvlab.logs.topicmap import TopicMap

    from .store import ResultStore

#: Up to this many runs, the default (no ``workers``, no scheduler) scores in this process: starting
#: the local Dask pool costs about 8 s and a run about 2 s, so with W workers n runs take about
#: 8 + 2n/W s through the pool and 2n s here. For n <= 4 this process is as fast or faster on
#: any number of cores (8 s at n = 4 against at least 9 s), and one file no longer takes 8-10 s
#: (issue 23). Above it the pool wins from n = 9 on two cores and sooner on more.
IN_PROCESS_MAX_RUNS = 4

__all__ = [
    "CODE_VERSION",
    "IN_PROCESS_MAX_RUNS",
    "CampaignResult",
    "RunTask",
    "base_row",
    "find_runs",
    "plan_campaign",
    "read_campaign_toml",
    "run_campaign",
    "score_task",
]


def base_row(task: RunTask, campaign: str | None = None) -> dict[str, Any]:
    """The ``runs`` columns known before the log is touched (the task's own); ``campaign``
    stores it under another campaign name (a sweep's setting)."""
    return {
        "campaign": task.campaign if campaign is None else campaign,
        "config_hash": task.config_hash,
        "code_version": CODE_VERSION,
        "run_key": task.run_key,
        "path": task.path,
        "case_name": task.case,
        "target_deg": task.target_deg,
        "expected": task.expected,
    }


def _error(row: dict[str, Any], err: BaseException, issues: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    """The result of a run that could not be scored: stored with its error, the campaign goes on."""
    row.update(status="error", error=error_message(err, row.get("path")), error_class=type(err).__name__)
    return {"status": "error", "row": row, "issues": issues or []}


def error_message(err: BaseException, run_path: str | None = None) -> str:
    """The one-line message stored for a run that failed: a uuvlab error's own message, else
    "internal error" (a bug: the class is stored beside it, the Python text is not shown).

    An error about the run's own file (``run_path``) is stored without the path: every line that
    shows it names the run already, and ``X.bag: X.bag: ...`` names it twice.
    """
    from uuvlab.errors import UuvlabError

    if isinstance(err, UuvlabError):
        text = _without_path(err, run_path)
        lines = text.strip().splitlines()
        return " ".join(line.strip() for line in lines) or type(err).__name__
    if isinstance(err, OSError):
        return f"cannot be read: {err.strerror or type(err).__name__}"
    return f"internal error ({type(err).__name__}), please report: uuvlab --debug inspect PATH shows where"


def _without_path(err: BaseException, run_path: str | None) -> str:
    """``err``'s text, its problem only when it is about ``run_path`` (another file, a map say, stays named)."""
    problem, where = getattr(err, "problem", None), getattr(err, "path", None)
    if run_path is not None and isinstance(problem, str) and where is not None and Path(where) == Path(run_path):
        return problem
    return str(err)


def score_task(task: RunTask) -> dict[str, Any]:
    """Score one run (runs in a Dask worker): a result dict, never an exception.

    ``status`` is ``ok``, ``error`` (with ``error``) or ``skipped`` (already in
    the store). ``row`` is the ``runs`` row, ``issues`` the log's issues.
    """
    from uuvlab.logs import open_log, sha256_of  # in the worker: the log layer is the heavy import
    from uuvlab.metrics.score import score_run

    row = base_row(task)
    cpu0 = time.process_time()
    t_hash = time.perf_counter()
    try:
        row["sha256"] = sha256_of(task.path)  # from the file, in this process: the run's identity
        row["hash_s"] = time.perf_counter() - t_hash
    except Exception as err:  # noqa: BLE001 - an unreadable file is recorded like any failing run
        row["sha256"] = "unreadable:" + task.path
        return _error(row, err)
    if row["sha256"] == task.stored_sha256:
        return {"status": "skipped", "row": row, "issues": []}
    issues: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    try:
        # sha256=: the digest just computed above, so the file is not hashed twice.
        log = open_log(task.path, _map_of(task), cache=task.cache, sha256=row["sha256"])
        if task.target is not None and log.target.empty:
            log = log.with_target(task.target)  # a heading-only log scored against the target given
        t1 = time.perf_counter()
        row["read_s"] = t1 - t0
        row.update(_log_columns(log))
        issues = [{"code": i.code, "message": i.message, "topic": i.topic} for i in log.issues]
        score = score_run(log, settings=task.settings)
        row["score_s"] = time.perf_counter() - t1
        row["cpu_s"] = time.process_time() - cpu0
    except Exception as err:  # noqa: BLE001 - one bad run must not stop the campaign; recorded with its error
        return _error(row, err, issues)
    d = score.to_dict()
    row.update({k: d[k] for k in FIGURE_NAMES})
    row.update(
        status=status_of(score),  # "ok", or "not_evaluated" (nothing Table 6 can judge: never a pass)
        error=None,
        error_class=None,
        failures=list(score.failures),
        score_json=json.dumps(d, sort_keys=True, allow_nan=False),
    )
    return {"status": row["status"], "row": row, "issues": issues}


def _map_of(task: RunTask) -> TopicMap | None:
    """The run's topic map, parsed in the worker (None: the contract, with guesses)."""
    from uuvlab.logs.topicmap import parse_map

    return None if task.topic_map is None else parse_map(task.topic_map.text, task.topic_map.where)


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
    """The tasks, each with the sha256 stored under its key, if any (one query per settings)."""
    if rescore:
        return list(tasks)
    keyed = []
    stored: dict[tuple[str, str], dict[str, str]] = {}
    for task in tasks:
        k = (task.campaign, task.config_hash)
        if k not in stored:
            stored[k] = store.stored_sha256s(*k, CODE_VERSION)
        keyed.append(replace(task, stored_sha256=stored[k].get(task.run_key)))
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
    this process without Dask, and so does the default for ``IN_PROCESS_MAX_RUNS`` (4) runs
    or fewer (the pool's start costs more than it saves there). ``rescore`` ignores the store.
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
            if res["status"] in ("ok", NOT_EVALUATED_STATUS):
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
        in_process = workers == 0 or (workers is None and len(keyed) <= IN_PROCESS_MAX_RUNS)
        if in_process and scheduler is None:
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
                row = {**base_row(task), "sha256": "unscored:" + task.path}
                res = _error(row, WorkerError(f"worker failed ({type(err).__name__}): {err}"))
            take(res)
            bar.update(1)
            fut.release()
    finally:
        client.close()  # type: ignore[no-untyped-call]  # distributed has no annotations
        if cluster is not None:
            cluster.close()
