"""A campaign's plan: which logs, under which name and settings (``plan_campaign``).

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
    topic_map = "rov.toml"         # optional: a topic map (relative to this folder) for the
                                   # runs under it, or an inline [topic_map] table
    [runs."case1.bag"]             # path relative to this file's folder
    case = "I"
    target_deg = 0.0               # or a schedule [[0, 15], [60, 90]] (t_s, deg): used when
                                   # the log has no target of its own
    expected = "pass"              # "pass" or "fail"
    topic_map = "other.toml"       # optional, this run's own map (a path or an inline table)

What a run's table says wins over the campaign-level ``topic_map``, which
wins over ``--topic-map`` / ``--target-deg`` (the command line fills in what
campaign.toml leaves open). A map and a given target are part of the run's
result key: a changed map or target scores the run again.
"""

from __future__ import annotations

import glob
import hashlib
import json
import os
import tomllib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from uuvlab.logs.detect import LOG_SUFFIXES
from uuvlab.logs.model import TargetSchedule, parse_target
from uuvlab.metrics.errors import SettingsError
from uuvlab.metrics.settings import ScoreSettings, Thresholds
from uuvlab.metrics.windows import Window

TOML_NAME = "campaign.toml"
_RUN_META_KEYS = {"case", "target_deg", "expected", "topic_map"}
_TOML_KEYS = {"name", "window", "thresholds", "runs", "topic_map"}


@dataclass(frozen=True)
class MapText:
    """A topic map as TOML text and where it came from (picklable; parsed in the worker)."""

    text: str
    where: str

    def digest(self) -> str:
        """sha256 (16 hex digits) of the map's sources: part of the run's result key."""
        from uuvlab.logs.topicmap import parse_map

        return hashlib.sha256(parse_map(self.text, self.where).key().encode()).hexdigest()[:16]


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
    #: the sha256 the store holds for this run's key (skipped when the file still has it)
    stored_sha256: str | None = None
    #: the topic map to read the log with (None: the contract, guesses for the rest)
    topic_map: MapText | None = None
    #: the target to use when the log has none (``uuvlab.logs.model.parse_target``)
    target: TargetSchedule | None = None

    @property
    def config_hash(self) -> str:
        """Hash of the scoring settings, the topic map and the given target (part of the store key)."""
        base = self.settings.config_hash()
        if self.topic_map is None and self.target is None:
            return base
        extra = json.dumps([base, self.topic_map.digest() if self.topic_map else None, self.target])
        return hashlib.sha256(extra.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class CampaignToml:
    """A parsed campaign.toml."""

    folder: Path
    name: str | None
    window: Window | None
    thresholds: Thresholds | None
    runs: dict[str, dict[str, Any]]
    topic_map: MapText | None = None
    #: per run, its target and topic map as parsed (``target``: TargetSchedule, ``topic_map``: MapText)
    parsed: dict[str, dict[str, Any]] = field(default_factory=dict)


def read_campaign_toml(path: Path) -> CampaignToml:
    """Parse and check a campaign.toml; errors name the file and the key."""
    from uuvlab.cliargs import read_text_input, require_inside

    require_inside(path, path.parent, "campaign file")  # a campaign.toml symlinked from elsewhere is not read
    try:
        data = tomllib.loads(read_text_input(path, "campaign file"))
    except tomllib.TOMLDecodeError as err:
        raise SettingsError(str(path), f"cannot read campaign file: {err}") from err
    except RecursionError:
        raise SettingsError(str(path), "cannot read campaign file: nested too deeply") from None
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
    known = ", ".join(sorted(_RUN_META_KEYS))
    checked: dict[str, dict[str, Any]] = {}
    for name, meta in runs.items():
        if not isinstance(meta, dict):
            raise SettingsError(f"{path}: runs.{name}", f"expected a table ({known})")
        for key in meta:
            if key not in _RUN_META_KEYS:
                raise SettingsError(f"{path}: runs.{name}.{key}", f"unknown key ({known})")
        if meta.get("expected") not in (None, "pass", "fail"):
            raise SettingsError(f"{path}: runs.{name}.expected", f"must be 'pass' or 'fail', got {meta['expected']!r}")
        checked[name] = _run_meta(path, name, meta)
    name = data.get("name")
    if name is not None and not isinstance(name, str):
        raise SettingsError(f"{path}: name", "expected a string")
    top = _map_of(path, "topic_map", data["topic_map"]) if "topic_map" in data else None
    return CampaignToml(path.parent, name, window, thresholds, runs, top, checked)


def _run_meta(path: Path, name: str, meta: dict[str, Any]) -> dict[str, Any]:
    """A run's table with its target parsed and its map read (errors name the file and the key)."""
    out = dict(meta)
    if "target_deg" in meta:
        try:
            out["target"] = parse_target(meta["target_deg"])
        except ValueError as err:
            raise SettingsError(f"{path}: runs.{name}.target_deg", str(err)) from None
        out["target_deg"] = _fixed(out["target"])
    if "topic_map" in meta:
        out["topic_map"] = _map_of(path, f"runs.{name}.topic_map", meta["topic_map"])
    return out


def _map_of(path: Path, key: str, value: object) -> MapText:
    """A ``topic_map`` value of campaign.toml: a file relative to its folder, or an inline table."""
    from uuvlab.cliargs import require_inside
    from uuvlab.errors import UuvlabError
    from uuvlab.logs.topicmap import parse_map, read_map_text

    try:
        if isinstance(value, str):
            f = path.parent / value
            require_inside(f, path.parent, "topic map")  # no absolute path, ../ or symlink out of the campaign
            text = read_map_text(f)
            parse_map(text, f)  # checked now, before anything is scored
            return MapText(text, str(f))
        if isinstance(value, dict):
            text = _inline_map_text(value)
            parse_map(text, f"{path}: {key}")
            return MapText(text, f"{path}: {key}")
    except UuvlabError as err:
        raise SettingsError(f"{path}: {key}", str(err)) from None
    raise SettingsError(f"{path}: {key}", "expected a map file name or a [topic_map] table")


def _inline_map_text(doc: dict[str, Any]) -> str:
    """An inline ``[topic_map]`` table as topic map TOML (the tables it holds, one per signal)."""
    from uuvlab.logs.topicmap import toml_value

    lines: list[str] = []
    for signal, body in doc.items():
        for entry in body if isinstance(body, list) else [body]:
            lines.append(f"[[{signal}]]" if isinstance(body, list) else f"[{signal}]")
            if not isinstance(entry, dict):
                raise SettingsError(f"topic_map.{signal}", "expected a table")
            lines += [f"{k} = {toml_value(v)}" for k, v in entry.items()]
    return "\n".join(lines) + "\n"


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
    matches nothing, or a folder without logs, is an error. A PATH that exists is
    that file or folder, whatever characters its name holds (``run[1].bag`` is not
    a pattern for ``run1.bag``); only a PATH that names nothing is a glob.
    """
    found: list[tuple[Path, Path]] = []
    seen = set()
    for text in paths:
        literal = os.path.lexists(text) or not glob.has_magic(text)
        matches = [text] if literal else sorted(glob.glob(text, recursive=True))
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
    topic_map: MapText | None = None,
    target: TargetSchedule | None = None,
) -> list[RunTask]:
    """The tasks of a campaign. ``window`` / ``thresholds`` given here override
    the campaign.toml ones, which override ``base``'s; ``topic_map`` / ``target``
    apply to the runs for which campaign.toml names none."""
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
            meta = toml.parsed.get(rel, {}) if rel else {}
        key = log.resolve().relative_to(root.resolve()).as_posix() if log != root else log.name
        tasks.append(
            RunTask(
                path=str(log),
                campaign=name,
                run_key=key,
                settings=replace(base, window=w, thresholds=t),
                case=meta.get("case"),
                target_deg=meta.get("target_deg") if "target" in meta else _fixed(target),
                expected=meta.get("expected"),
                cache=cache,
                topic_map=meta.get("topic_map") or (toml.topic_map if toml else None) or topic_map,
                target=meta.get("target") or target,
            )
        )
    return _unique_keys(tasks)


def _fixed(target: TargetSchedule | None) -> float | None:
    """The one heading of a fixed target (the store's target_deg column), None for a schedule."""
    return target[0][1] if target and len(target) == 1 else None


def _unique_keys(tasks: list[RunTask]) -> list[RunTask]:
    """The tasks with distinct run keys: logs of two folders that share a relative path
    (``a/x.bag`` and ``b/x.bag`` named on one command line) are keyed by their full path."""
    count: dict[str, int] = {}
    for task in tasks:
        count[task.run_key] = count.get(task.run_key, 0) + 1
    return [replace(t, run_key=Path(t.path).resolve().as_posix()) if count[t.run_key] > 1 else t for t in tasks]


def _inside(path: Path, folder: Path) -> bool:
    try:
        path.resolve().relative_to(folder.resolve())
        return True
    except ValueError:
        return False
