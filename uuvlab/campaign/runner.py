"""Campaign scoring: many runs through Dask, results into the DuckDB store.

A campaign is a set of log files (folders are searched, globs expanded). A
``campaign.toml`` in a run's folder (or a parent folder up to the one named
on the command line) gives the campaign's name, scoring settings and per-run
metadata::

    name = "paper"                 # campaign name unless --campaign is given (read from
                                   # the first folder named on the command line)
    [window]                       # optional, the Window fields
    kind = "from"
    start_s = 20.0
    [thresholds]                   # optional, the Thresholds fields
    max_std_deviation_deg = 3.0
    [runs."case1.bag"]             # path relative to this file's folder
    case = "I"
    target_deg = 0.0
    expected = "pass"              # "pass" or "fail"

Runs are scored by Dask workers (local worker processes bound to 127.0.0.1
by default, or an existing cluster given by its scheduler address); each
worker returns a plain result dict, and only this process writes the store,
one transaction per run. A run whose sha256, scoring config hash and code
version are already in the store is skipped (hashing is done by the worker,
before the log is parsed). A run that cannot be opened or scored is stored
with status ``error`` and its message; the campaign goes on.
"""

from __future__ import annotations

import glob
import hashlib
import json
import os
import time
import tomllib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from uuvlab.metrics.errors import SettingsError
from uuvlab.metrics.score import FIGURE_NAMES, ScoreSettings, Thresholds
from uuvlab.metrics.windows import Window
from uuvlab.onboard import __version__ as CODE_VERSION

#: File suffixes taken as logs when a folder is searched (a folder with a
#: metadata.yaml is a ROS 2 bag and taken whole; open_log reads zips of logs).
LOG_SUFFIXES = (".bag", ".mcap", ".db3", ".zip")
TOML_NAME = "campaign.toml"
_RUN_META_KEYS = {"case", "target_deg", "expected"}
_TOML_KEYS = {"name", "window", "thresholds", "runs"}


@dataclass(frozen=True)
class RunTask:
    """One run to score: what a worker needs, picklable."""

    path: str
    campaign: str
    run_key: str
    settings: ScoreSettings
    case: str | None = None
    target_deg: float | None = None
    expected: str | None = None
    cache: bool = True
    known_sha256: frozenset[str] = field(default_factory=frozenset)

    @property
    def config_hash(self) -> str:
        """Hash of the scoring settings (part of the store key)."""
        return self.settings.config_hash()


@dataclass(frozen=True)
class CampaignToml:
    """A parsed campaign.toml."""

    folder: Path
    name: str | None
    window: Window | None
    thresholds: Thresholds | None
    runs: dict[str, dict[str, Any]]


def read_campaign_toml(path: Path) -> CampaignToml:
    """Parse and check a campaign.toml; errors name the file and the key."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise SettingsError(str(path), f"cannot read campaign file: {err}") from err
    for key in data:
        if key not in _TOML_KEYS:
            raise SettingsError(f"{path}: {key}", f"unknown key (known: {', '.join(sorted(_TOML_KEYS))})")
    try:
        window = Window.from_dict(data["window"]) if "window" in data else None
        thresholds = Thresholds.from_dict(data["thresholds"]) if "thresholds" in data else None
    except SettingsError as err:
        raise SettingsError(f"{path}: {err.where}", err.problem) from None
    runs = data.get("runs", {})
    if not isinstance(runs, dict):
        raise SettingsError(f"{path}: runs", "expected a table of runs")
    for name, meta in runs.items():
        if not isinstance(meta, dict):
            raise SettingsError(f"{path}: runs.{name}", "expected a table (case, target_deg, expected)")
        for key in meta:
            if key not in _RUN_META_KEYS:
                raise SettingsError(f"{path}: runs.{name}.{key}", "unknown key (case, target_deg, expected)")
        if meta.get("expected") not in (None, "pass", "fail"):
            raise SettingsError(f"{path}: runs.{name}.expected", f"must be 'pass' or 'fail', got {meta['expected']!r}")
    name = data.get("name")
    if name is not None and not isinstance(name, str):
        raise SettingsError(f"{path}: name", "expected a string")
    return CampaignToml(path.parent, name, window, thresholds, runs)


def _is_ros2_dir(path: Path) -> bool:
    return path.is_dir() and (path / "metadata.yaml").is_file()


def _walk(folder: Path) -> Iterator[Path]:
    """Logs under a folder, sorted; hidden folders (caches) are skipped."""
    if _is_ros2_dir(folder):
        yield folder
        return
    for entry in sorted(folder.iterdir()):
        if entry.name.startswith("."):
            continue
        if entry.is_dir():
            yield from _walk(entry)
        elif entry.suffix in LOG_SUFFIXES:
            yield entry


def find_runs(paths: Sequence[str]) -> list[tuple[Path, Path]]:
    """``(root, log path)`` for every log named by PATHs (files, folders or globs).

    ``root`` is the folder the run's key is taken relative to. A PATH that
    matches nothing, or a folder without logs, is an error.
    """
    found: list[tuple[Path, Path]] = []
    seen = set()
    for text in paths:
        matches = sorted(glob.glob(text, recursive=True)) if glob.has_magic(text) else [text]
        matches = [m for m in matches if os.path.exists(m)]
        if not matches:
            raise SettingsError(text, "no such file or folder")
        for m in matches:
            p = Path(m)
            if p.is_file() and _is_ros2_dir(p.parent):
                p = p.parent  # a storage file of a ROS 2 bag: the bag is the run
            if p.is_dir() and not _is_ros2_dir(p):
                logs = list(_walk(p))
                if not logs:
                    raise SettingsError(text, f"no log files ({', '.join(LOG_SUFFIXES)} or ROS 2 bag folders) in it")
                pairs = [(p, log) for log in logs]
            else:
                pairs = [(p.parent, p)]
            for root, log in pairs:
                key = log.resolve()
                if key not in seen:
                    seen.add(key)
                    found.append((root, log))
    return found


def _toml_for(log: Path, root: Path, cache: dict[Path, CampaignToml | None]) -> CampaignToml | None:
    """The nearest campaign.toml from the log's folder up to ``root``."""
    folder = log.parent
    root_r = root.resolve()
    while True:
        if folder not in cache:
            f = folder / TOML_NAME
            cache[folder] = read_campaign_toml(f) if f.is_file() else None
        if cache[folder] is not None:
            return cache[folder]
        if folder.resolve() == root_r or folder.resolve() == folder.resolve().parent:
            return None
        folder = folder.parent


def plan_campaign(
    paths: Sequence[str],
    campaign: str | None = None,
    *,
    base: ScoreSettings | None = None,
    window: Window | None = None,
    thresholds: Thresholds | None = None,
    cache: bool = True,
) -> list[RunTask]:
    """The tasks of a campaign. ``window`` / ``thresholds`` given here override
    the campaign.toml ones, which override ``base``'s."""
    base = base or ScoreSettings()
    tomls: dict[Path, CampaignToml | None] = {}
    runs = find_runs(paths)
    name = campaign
    if name is None:
        # The campaign.toml of the first folder named (not of a subfolder: scoring datasets/
        # is not scoring datasets/paper), else that folder's name.
        first_root = runs[0][0]
        f = first_root / TOML_NAME
        toml = read_campaign_toml(f) if f.is_file() else None
        name = (toml.name if toml and toml.name else None) or first_root.resolve().name or "default"
    tasks = []
    for root, log in runs:
        toml = _toml_for(log, root, tomls)
        w = window or (toml.window if toml else None) or base.window
        t = thresholds or (toml.thresholds if toml else None) or base.thresholds
        meta: dict[str, Any] = {}
        if toml is not None:
            rel = log.resolve().relative_to(toml.folder.resolve()).as_posix() if _inside(log, toml.folder) else None
            meta = toml.runs.get(rel, {}) if rel else {}
        key = log.resolve().relative_to(root.resolve()).as_posix() if log != root else log.name
        tasks.append(
            RunTask(
                path=str(log),
                campaign=name,
                run_key=key,
                settings=replace(base, window=w, thresholds=t),
                case=meta.get("case"),
                target_deg=meta.get("target_deg"),
                expected=meta.get("expected"),
                cache=cache,
            )
        )
    return tasks


def _inside(path: Path, folder: Path) -> bool:
    try:
        path.resolve().relative_to(folder.resolve())
        return True
    except ValueError:
        return False


def _base_row(task: RunTask) -> dict[str, Any]:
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


def score_task(task: RunTask) -> dict[str, Any]:
    """Score one run (runs in a Dask worker): a result dict, never an exception.

    ``status`` is ``ok``, ``error`` (with ``error``) or ``skipped`` (already in
    the store). ``row`` is the ``runs`` row, ``issues`` the log's issues.
    """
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
        row.update(sha256="unreadable:" + task.path, status="error", error=str(err))
        return {"status": "error", "row": row, "issues": []}
    if row["sha256"] in task.known_sha256:
        return {"status": "skipped", "row": row, "issues": []}
    issues: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    try:
        log = open_log(task.path, cache=task.cache)
        t1 = time.perf_counter()
        row["read_s"] = t1 - t0
        meta = getattr(log, "meta", None)
        row["log_format"] = getattr(meta, "format", None)
        row["software_version"] = getattr(log, "software_version", None)
        issues = [
            {
                "code": getattr(i, "code", None),
                "message": getattr(i, "message", str(i)),
                "topic": getattr(i, "topic", None),
            }
            for i in (getattr(log, "issues", None) or ())
        ]
        row["controller_config_hash"] = _controller_hash(log)
        score = score_run(log, settings=task.settings)
        row["score_s"] = time.perf_counter() - t1
        row["cpu_s"] = time.process_time() - cpu0
    except Exception as err:  # noqa: BLE001 - one bad run must not stop the campaign; recorded with its error
        from uuvlab.errors import UuvlabError

        text = str(err) if isinstance(err, UuvlabError) else f"{type(err).__name__}: {err}"
        row.update(status="error", error=text)
        return {"status": "error", "row": row, "issues": issues}
    d = score.to_dict()
    row.update({k: d[k] for k in FIGURE_NAMES})
    row.update(
        status="ok",
        error=None,
        failures=list(score.failures),
        score_json=json.dumps(d, sort_keys=True, allow_nan=False),
    )
    return {"status": "ok", "row": row, "issues": issues}


def _controller_hash(log: Any) -> str | None:
    try:
        cfg = log.controller_config()
    except Exception:  # noqa: BLE001 - an unreadable config is one of the log's issues, not a scoring failure
        return None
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


def run_campaign(
    tasks: Sequence[RunTask],
    store: Any,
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
    keyed = []
    known_cache: dict[tuple[str, str], frozenset[str]] = {}
    for task in tasks:
        k = (task.campaign, task.config_hash)
        if k not in known_cache:
            known_cache[k] = frozenset() if rescore else frozenset(store.scored_sha256s(*k, CODE_VERSION))
        keyed.append(replace(task, known_sha256=known_cache[k]))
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
    bar: Any,
) -> None:
    import logging

    from distributed import Client, LocalCluster, as_completed

    from uuvlab.errors import UsageError

    cluster = None
    try:
        if scheduler:
            client = Client(scheduler, timeout="10s")
        else:
            n = workers or os.cpu_count() or 1
            cluster = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
            client = Client(cluster)
    except (OSError, TimeoutError) as err:
        if cluster is not None:
            cluster.close()
        raise UsageError(f"cannot reach the Dask scheduler {scheduler or 'local'}: {err}") from err
    try:
        futures = client.map(score_task, list(tasks), pure=False)
        by_future = dict(zip(futures, tasks))
        for fut in as_completed(futures):
            task = by_future[fut]
            try:
                res = fut.result()
            except Exception as err:  # noqa: BLE001 - a worker that died (killed, out of memory): record, go on
                row = _base_row(task)
                row.update(
                    sha256="unscored:" + task.path, status="error", error=f"worker failed: {type(err).__name__}: {err}"
                )
                res = {"status": "error", "row": row, "issues": []}
            take(res)
            bar.update(1)
            fut.release()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
