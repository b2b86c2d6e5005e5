"""The ``uuvlab score`` and ``uuvlab compare`` verbs (registered in ``uuvlab.cli``).

``score`` exits 0 when every run of the campaign was scored (whether it
passed, failed or could not be evaluated: NOT EVALUATED is a result, with its reason, not an
error), 1 when the store holds any of them as could not be opened or
scored (``ERROR``; each stored with its error), whether this invocation scored
it or found it already in the store; 2 on a usage or setup error (an existing
``--csv`` / ``--html`` among them: refused before anything is scored).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from uuvlab.cliargs import OutputGuard, Subparsers
from uuvlab.errors import UsageError
from uuvlab.metrics.format import fmt_value

from .store import default_db
from .verdict import ERROR, FAIL, NOT_EVALUATED, NOT_EVALUATED_STATUS, PASS, as_expected, reason_text, verdict

if TYPE_CHECKING:  # the registrar stays light: pandas and the runner only when a verb runs
    import pandas as pd

    from uuvlab.logs.model import TargetSchedule

    from .plan import MapText
    from .runner import CampaignResult, RunTask

_SCHEMES = ("tcp://", "tls://", "inproc://", "ucx://")


def _parse_overrides(items: Iterable[str]) -> tuple[tuple[str, Any], ...]:
    """``--set KEY=VALUE`` items as ``ScoreSettings.replay_overrides`` (values JSON when they parse)."""
    out = []
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise UsageError(f"--set expects KEY=VALUE (e.g. pid.kp=0.6), got {item!r}")
        try:
            value = json.loads(text)
        except json.JSONDecodeError:
            value = text
        except RecursionError:
            raise UsageError(f"--set {key}: value nested too deeply") from None
        out.append((key.strip(), value))
    return tuple(out)


def print_table6(runs: pd.DataFrame, out: TextIO) -> None:
    """The per-run Table 6 (max |e|, mean e, std e) with settling time and verdict."""
    w = min(60, max([3] + [len(str(k)) for k in runs["run_key"]]))
    header = f"{'run':<{w}} {'case':<8} {'max|e| deg':>10} {'mean e deg':>10} {'std e deg':>10} {'settle s':>9}  result"
    print(header, file=out)
    print("-" * len(header), file=out)
    for r in runs.itertuples():
        result: str = verdict(r.status, r.passed)
        if as_expected(r.status, r.passed, r.expected) is False:
            result += f" (expected {str(r.expected)})"
        why = reason_text(r.status, r.error, getattr(r, "failures", None), getattr(r, "not_evaluated_reason", None))
        if why:  # never a FAIL or NOT EVALUATED without its reason
            result += f": {why}"
        case = r.case_name if isinstance(r.case_name, str) else ""
        print(
            f"{str(r.run_key)[:w]:<{w}} {case[:8]:<8} {fmt_value(r.max_abs_deviation_deg):>10} "
            f"{fmt_value(r.mean_deviation_deg):>10} {fmt_value(r.std_deviation_deg):>10} "
            f"{fmt_value(r.settling_time_s, 1):>9}  {result}",
            file=out,
        )


def _progress_line(res: dict[str, Any], out: TextIO) -> None:
    """One line per run as its result arrives."""
    row = res["row"]
    if res["status"] == "skipped":
        print(f"skipped {row['path']} (already scored)", file=out, flush=True)
    elif res["status"] == "error":
        print(f"error   {row['path']}: {row.get('error')}", file=out, flush=True)
    elif res["status"] == NOT_EVALUATED_STATUS:
        print(f"scored  {row['path']}: {NOT_EVALUATED}: {row.get('not_evaluated_reason')}", file=out, flush=True)
    else:
        result = verdict(res["status"], row.get("passed"))
        print(
            f"scored  {row['path']}: std {fmt_value(row.get('std_deviation_deg'))} deg {result}", file=out, flush=True
        )


def _check_overrides(overrides: tuple[tuple[str, Any], ...]) -> None:
    """``--set`` overrides that the controller config takes (a UsageError before any scoring)."""
    from uuvlab.errors import ConfigError
    from uuvlab.onboard import ControllerConfig

    try:
        ControllerConfig().with_overrides(dict(overrides))
    except ConfigError as err:
        raise UsageError(f"--set: {err}") from None


def _check_outputs(args: argparse.Namespace) -> None:
    """--csv / --html that would be refused after scoring are refused now, before it."""
    from pathlib import Path

    from uuvlab.logs.errors import OutputExistsError

    for option, out in (("--csv", args.csv), ("--html", args.html), ("--junit", args.junit)):
        if out is None:
            continue
        path = Path(out)
        if (path.exists() or path.is_symlink()) and not args.force:
            raise OutputExistsError(path, "exists already (pass --force to replace it)")
        folder = path.parent if str(path.parent) else Path(".")
        if not folder.is_dir():
            raise UsageError(f"{option} {out}: folder {folder} does not exist")
        if path.is_dir():
            raise UsageError(f"{option} {out}: is a folder")


def _guard_outputs(args: argparse.Namespace) -> None:
    """--csv, --html and --db never replace a log, a bag's file, a settings file or the database (--force or not)."""
    from .check_cli import input_guard

    guard = input_guard(args.paths, args.topic_map)
    guard.check("--db", args.db)
    guard = OutputGuard(guard.files, guard.folders, Path(args.db).resolve())
    guard.check("--csv", args.csv)
    guard.check("--html", args.html)


def _plan(args: argparse.Namespace) -> list[RunTask]:
    """The campaign's tasks from the command line (usage errors before anything is scored)."""
    from uuvlab.metrics.settings import ScoreSettings, Thresholds
    from uuvlab.metrics.windows import Window

    from .runner import plan_campaign

    if args.workers is not None and args.workers < 0:
        raise UsageError("--workers must be >= 0")
    if args.scheduler and not args.scheduler.startswith(_SCHEMES):
        raise UsageError(f"--scheduler expects an address like tcp://127.0.0.1:8786, got {args.scheduler!r}")
    base = ScoreSettings(replay=args.replay, replay_overrides=_parse_overrides(args.set or ()))
    if args.set and not args.replay:
        raise UsageError("--set changes the replayed controller: use it with --replay")
    _check_overrides(base.replay_overrides)
    _guard_outputs(args)  # an input named as an output: refused as that, before "exists already"
    _check_outputs(args)
    window = Window.parse(args.window) if args.window else None
    thresholds = Thresholds(max_std_deviation_deg=args.max_std) if args.max_std is not None else None
    topic_map, target = _map_and_target(args)
    return plan_campaign(
        args.paths,
        args.campaign,
        base=base,
        window=window,
        thresholds=thresholds,
        cache=not args.no_cache,
        topic_map=topic_map,
        target=target,
    )


def _map_and_target(args: argparse.Namespace) -> tuple[MapText | None, TargetSchedule | None]:
    """``--topic-map`` (read and checked now) and ``--target-deg`` (parsed now)."""
    from pathlib import Path

    from uuvlab.logs.model import target_option
    from uuvlab.logs.topicmap import parse_map, read_map_text

    from .plan import MapText

    topic_map = None
    if args.topic_map:
        text = read_map_text(args.topic_map)
        parse_map(text, Path(args.topic_map))  # a bad map is one line before anything is scored
        topic_map = MapText(text, str(args.topic_map))
    return topic_map, target_option(args.target_deg)


def _this_campaign(runs: pd.DataFrame, tasks: list[RunTask], code_version: str) -> pd.DataFrame:
    """The stored rows of this invocation's runs (one per task: its key, settings, code version), by run key."""
    wanted = {(t.run_key, t.config_hash) for t in tasks}
    runs = runs[[(k, c) in wanted for k, c in zip(runs["run_key"], runs["config_hash"])]]
    return runs[runs["code_version"] == code_version].sort_values("run_key", kind="stable").reset_index(drop=True)


def summary_line(runs: pd.DataFrame, result: CampaignResult) -> str:
    """The closing line, counted from the stored rows (so it always agrees with the store and the CSV)."""
    results = [verdict(s, p) for s, p in zip(runs["status"], runs["passed"])]
    return (
        f"{len(runs)} runs: {results.count(PASS)} passed, {results.count(FAIL)} failed, "
        f"{results.count(NOT_EVALUATED)} not evaluated, {results.count(ERROR)} could not be scored ({result.scored + result.failed} scored now, "
        f"{result.skipped} already in the database)"
    )


def _write_reports(args: argparse.Namespace, runs: pd.DataFrame, campaign: str, window: str) -> None:
    """The --csv / --html outputs asked for."""
    from .report import write_csv, write_html, write_junit
    from .runner import CODE_VERSION

    if args.csv:
        write_csv(runs, args.csv, overwrite=args.force)
        print(f"wrote {args.csv}", file=sys.stdout)
    if args.html:
        notes = [f"Evaluation window: {window}. uuvlab {CODE_VERSION}."]
        write_html(runs, args.html, f"uuvlab scoreboard: {campaign}", notes, overwrite=args.force)
        print(f"wrote {args.html}", file=sys.stdout)
    if args.junit:
        write_junit(runs, args.junit, f"uuvlab score: {campaign}", overwrite=args.force)
        print(f"wrote {args.junit}", file=sys.stdout)


def _cmd_score(args: argparse.Namespace) -> int:
    """Handler of ``uuvlab score``: plan, score into the store, print Table 6, write the reports."""
    from uuvlab.metrics.windows import window_lines

    from .runner import CODE_VERSION, run_campaign
    from .store import ResultStore

    tasks = _plan(args)
    out = sys.stdout
    with ResultStore(args.db) as store:
        result = run_campaign(
            tasks,
            store,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=not args.quiet,
            rescore=args.rescore,
            on_result=lambda res: _progress_line(res, out),
        )
        campaign = tasks[0].campaign
        runs = _this_campaign(store.runs(campaign), tasks, CODE_VERSION)
    window, per_run = window_lines({t.run_key: t.settings.window.describe() for t in tasks})
    print("", file=out)
    print(f"campaign {campaign!r} ({window}; uuvlab {CODE_VERSION}; db {args.db})", file=out)
    for line in per_run:
        print(line, file=out)
    print_table6(runs, out)
    _target_lines(runs, tasks, out)
    _evaluation_lines(runs, out)
    print(summary_line(runs, result), file=out)
    _write_reports(args, runs, campaign, window)
    # The store's state decides, not what this invocation did: a run stored as ERROR stays one.
    errors = sum(verdict(s, p) == ERROR for s, p in zip(runs["status"], runs["passed"]))
    return 1 if errors or len(runs) != len(tasks) else 0


def _target_lines(runs: pd.DataFrame, tasks: list[RunTask], out: TextIO) -> None:
    """Which runs were scored against a given target (their logs have none), and which target."""
    from uuvlab.logs.model import describe_target

    given = set(runs.loc[runs["target_source"] == "given", "run_key"]) if "target_source" in runs else set()
    by_target: dict[str, list[str]] = {}
    for t in tasks:
        if t.run_key in given and t.target is not None:
            by_target.setdefault(describe_target(t.target), []).append(t.run_key)
    for text, keys in by_target.items():
        print(f"target given ({text}), the log has none: {', '.join(keys)}", file=out)


def _evaluation_lines(runs: pd.DataFrame, out: TextIO) -> None:
    """Per scored run, the stretches left out of its Table 6 and a window chosen for its log (NOT
    EVALUATED runs say theirs in the table already)."""
    for r in runs.itertuples():
        if r.status != "ok":
            continue
        spans, note = getattr(r, "excluded_spans", None), getattr(r, "window_note", None)
        if isinstance(spans, str) and spans:
            print(f"left out of {r.run_key} (no heading controller engaged): {spans}", file=out)
        if isinstance(note, str) and note:
            print(f"window of {r.run_key}: {note}", file=out)


def _yes_no(passed: object) -> str:
    """A pass flag of the comparison table: yes, no, or - (no result)."""
    return "-" if passed is None else ("yes" if passed else "no")


def _cmd_compare(args: argparse.Namespace) -> int:
    """Handler of ``uuvlab compare``: the per-run table and the summary line."""
    from .compare import compare_campaigns, split_key, unmatched_text
    from .report import write_atomic
    from .store import ResultStore

    OutputGuard.of((), args.db).check("--csv", args.csv)
    with ResultStore(args.db, read_only=True) as store:
        cmp = compare_campaigns(store, args.campaign_a, args.campaign_b, metric=args.metric)
    out = sys.stdout
    print(f"{cmp.metric}: A = {cmp.campaign_a!r}, B = {cmp.campaign_b!r}", file=out)
    header = f"{'run':<34} {'A':>10} {'B':>10} {'B - A':>10}  change      pass A/B  digest"
    print(header, file=out)
    print("-" * len(header), file=out)
    for r in cmp.table.itertuples():
        name, digest = split_key(r.run_key)  # an upload: its name here, its sha256 (first 12) at the end
        print(
            f"{name[:34]:<34} {fmt_value(r.a):>10} {fmt_value(r.b):>10} {fmt_value(r.delta):>10}  "
            f"{r.change:<11} {_yes_no(r.passed_a) + '/' + _yes_no(r.passed_b):<9} {digest[:12]}".rstrip(),
            file=out,
        )
    s = cmp.summary
    print(
        f"matched {s['matched']} of {s['runs_a']} (A) / {s['runs_b']} (B) runs: {s['better']} better, "
        f"{s['worse']} worse, {s['same']} same; mean {fmt_value(s['mean_a'])} -> {fmt_value(s['mean_b'])}; "
        f"{unmatched_text(s)}",
        file=out,
    )
    if args.csv:
        write_atomic(args.csv, cmp.table.to_csv(index=False), overwrite=args.force)
        print(f"wrote {args.csv}", file=out)
    return 0


def add_score(sub: Subparsers) -> None:
    """Register ``uuvlab score``."""
    p = sub.add_parser(
        "score",
        help="score runs or whole campaigns (Table 6 and more) into a DuckDB database",
        description="Score logs (files, folders, globs) in parallel with Dask and store the results.",
    )
    p.add_argument("paths", nargs="+", metavar="PATH", help="log files, folders (searched) or globs")
    p.add_argument("--campaign", help="campaign name (default: campaign.toml's name, else the folder's name)")
    p.add_argument("--replay", action="store_true", help="also re-run each log through the onboard code")
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="with --replay: a controller config override, e.g. pid.kp=0.6 (repeatable)",
    )
    p.add_argument(
        "--topic-map", metavar="TOML", help="topic map for the runs campaign.toml gives none (see uuvlab inspect)"
    )
    p.add_argument(
        "--target-deg",
        metavar="DEG|T:DEG,...",
        help="target heading for logs without one: fixed (45) or a schedule (0:45,60:90; t in s from the start)",
    )
    p.add_argument("--window", help="evaluation window: arrival[:BAND] (default), whole, from:T, interval:T0:T1")
    p.add_argument("--max-std", type=float, help="pass threshold on the std deviation, deg (default 3)")
    p.add_argument(
        "--workers",
        type=int,
        # the 4 is runner.IN_PROCESS_MAX_RUNS, spelt out: importing the runner here would make the registrar heavy
        help="local Dask worker processes (default: CPU count, in-process for up to 4 runs; 0: no Dask)",
    )
    p.add_argument("--scheduler", metavar="ADDRESS", help="use an existing Dask cluster, e.g. tcp://127.0.0.1:8786")
    p.add_argument("--db", default=default_db(), help=f"results database (default {default_db()}: the dashboard's)")
    p.add_argument("--csv", metavar="OUT", help="write one CSV row per run")
    p.add_argument("--html", metavar="OUT", help="write a self-contained HTML scoreboard")
    p.add_argument(
        "--junit", metavar="OUT.xml", help="write a JUnit XML report (NOT EVALUATED runs as skipped, with the reason)"
    )
    p.add_argument("--force", action="store_true", help="replace existing --csv / --html / --junit outputs")
    p.add_argument("--rescore", action="store_true", help="score again runs already in the database")
    p.add_argument("--no-cache", action="store_true", help="do not use the log layer's cache")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=_cmd_score)


def add_compare(sub: Subparsers) -> None:
    """Register ``uuvlab compare``."""
    p = sub.add_parser("compare", help="compare two scored campaigns run by run")
    p.add_argument("campaign_a", metavar="CAMPAIGN_A")
    p.add_argument("campaign_b", metavar="CAMPAIGN_B")
    p.add_argument("--db", default=default_db(), help=f"results database (default {default_db()}: the dashboard's)")
    p.add_argument("--metric", default="std_deviation_deg", help="figure to compare by (default std_deviation_deg)")
    p.add_argument("--csv", metavar="OUT", help="write the per-run comparison as CSV")
    p.add_argument("--force", action="store_true", help="replace an existing --csv output")
    p.set_defaults(handler=_cmd_compare)


def register(sub: Subparsers) -> None:
    """Both verbs (the entry in ``uuvlab.cli.REGISTRARS``)."""
    add_score(sub)
    add_compare(sub)


__all__: list[str] = ["register", "add_score", "add_compare", "print_table6", "summary_line"]
