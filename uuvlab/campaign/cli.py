"""The ``uuvlab score`` and ``uuvlab compare`` verbs (registered in ``uuvlab.cli``).

``score`` exits 0 when every run was scored (whether it passed or not), 1 when
some run could not be opened or scored (each is stored with its error), 2 on
a usage or setup error.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Iterable
from typing import Any, TextIO

from uuvlab.errors import UsageError


def _fmt(value: Any, digits: int = 3) -> str:
    import pandas as pd

    if value is None or (isinstance(value, float) and pd.isna(value)):
        return "-"
    return f"{float(value):.{digits}f}"


def _parse_overrides(items: Iterable[str]) -> tuple:
    out = []
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise UsageError(f"--set expects KEY=VALUE (e.g. pid.kp=0.6), got {item!r}")
        try:
            value = json.loads(text)
        except json.JSONDecodeError:
            value = text
        out.append((key.strip(), value))
    return tuple(out)


def print_table6(runs: Any, out: TextIO) -> None:
    """The per-run Table 6 (max |e|, mean e, std e) with settling time and verdict."""
    w = min(60, max([3] + [len(str(k)) for k in runs["run_key"]]))
    header = f"{'run':<{w}} {'case':<8} {'max|e| deg':>10} {'mean e deg':>10} {'std e deg':>10} {'settle s':>9}  result"
    print(header, file=out)
    print("-" * len(header), file=out)
    for r in runs.itertuples():
        if r.status != "ok":
            verdict = f"ERROR: {r.error}"
        else:
            verdict = "PASS" if bool(r.passed) else "FAIL"
            if (
                isinstance(r.expected, str)
                and r.expected in ("pass", "fail")
                and (r.expected == "pass") != bool(r.passed)
            ):
                verdict += f" (expected {r.expected})"
        case = r.case_name if isinstance(r.case_name, str) else ""
        print(
            f"{str(r.run_key)[:w]:<{w}} {case[:8]:<8} {_fmt(r.max_abs_deviation_deg):>10} "
            f"{_fmt(r.mean_deviation_deg):>10} {_fmt(r.std_deviation_deg):>10} {_fmt(r.settling_time_s, 1):>9}  "
            f"{verdict}",
            file=out,
        )


def _cmd_score(args: argparse.Namespace) -> int:
    from uuvlab.metrics.score import ScoreSettings, Thresholds
    from uuvlab.metrics.windows import Window

    from .report import write_csv, write_html
    from .runner import CODE_VERSION, plan_campaign, run_campaign
    from .store import ResultStore

    if args.workers is not None and args.workers < 0:
        raise UsageError("--workers must be >= 0")
    if args.scheduler and not args.scheduler.startswith(("tcp://", "tls://", "inproc://", "ucx://")):
        raise UsageError(f"--scheduler expects an address like tcp://127.0.0.1:8786, got {args.scheduler!r}")
    base = ScoreSettings(replay=args.replay, replay_overrides=_parse_overrides(args.set or ()))
    if args.set and not args.replay:
        raise UsageError("--set changes the replayed controller: use it with --replay")
    window = Window.parse(args.window) if args.window else None
    thresholds = Thresholds(max_std_deviation_deg=args.max_std) if args.max_std is not None else None
    tasks = plan_campaign(
        args.paths, args.campaign, base=base, window=window, thresholds=thresholds, cache=not args.no_cache
    )
    out = sys.stdout

    def line(res: dict[str, Any]) -> None:
        row = res["row"]
        if res["status"] == "skipped":
            print(f"skipped {row['path']} (already scored)", file=out, flush=True)
        elif res["status"] == "error":
            print(f"error   {row['path']}: {row.get('error')}", file=out, flush=True)
        else:
            verdict = "PASS" if row.get("passed") else "FAIL"
            print(
                f"scored  {row['path']}: std {_fmt(row.get('std_deviation_deg'))} deg {verdict}", file=out, flush=True
            )

    with ResultStore(args.db) as store:
        result = run_campaign(
            tasks,
            store,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=not args.quiet,
            rescore=args.rescore,
            on_result=line,
        )
        wanted = {(r["row"]["sha256"], r["row"]["config_hash"]) for r in result.results}
        campaign = tasks[0].campaign
        runs = store.runs(campaign)
    runs = runs[[(s, c) in wanted for s, c in zip(runs["sha256"], runs["config_hash"])]]
    runs = runs[runs["code_version"] == CODE_VERSION].sort_values("run_key", kind="stable").reset_index(drop=True)
    print("", file=out)
    print(
        f"campaign {campaign!r} ({tasks[0].settings.window.describe()}; uuvlab {CODE_VERSION}; db {args.db})", file=out
    )
    print_table6(runs, out)
    print(
        f"{len(tasks)} runs: {result.scored} scored, {result.skipped} already in the database, "
        f"{result.failed} could not be scored",
        file=out,
    )
    if args.csv:
        write_csv(runs, args.csv, overwrite=args.force)
        print(f"wrote {args.csv}", file=out)
    if args.html:
        notes = [f"Evaluation window: {tasks[0].settings.window.describe()}. uuvlab {CODE_VERSION}."]
        write_html(runs, args.html, f"uuvlab scoreboard: {campaign}", notes, overwrite=args.force)
        print(f"wrote {args.html}", file=out)
    return 1 if result.failed else 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from .compare import compare_campaigns
    from .report import write_atomic
    from .store import ResultStore

    with ResultStore(args.db, read_only=True) as store:
        cmp = compare_campaigns(store, args.campaign_a, args.campaign_b, metric=args.metric)
    out = sys.stdout
    print(f"{cmp.metric}: A = {cmp.campaign_a!r}, B = {cmp.campaign_b!r}", file=out)
    header = f"{'run':<34} {'A':>10} {'B':>10} {'B - A':>10}  change      pass A/B"
    print(header, file=out)
    print("-" * len(header), file=out)
    for r in cmp.table.itertuples():
        pa = "-" if r.passed_a is None else ("yes" if r.passed_a else "no")
        pb = "-" if r.passed_b is None else ("yes" if r.passed_b else "no")
        print(
            f"{str(r.run_key)[:34]:<34} {_fmt(r.a):>10} {_fmt(r.b):>10} {_fmt(r.delta):>10}  {r.change:<11} {pa}/{pb}",
            file=out,
        )
    s = cmp.summary
    print(
        f"matched {s['matched']} of {s['runs_a']} (A) / {s['runs_b']} (B) runs: {s['better']} better, "
        f"{s['worse']} worse, {s['same']} same; mean {_fmt(s['mean_a'])} -> {_fmt(s['mean_b'])}; "
        f"passed {s['passed_a']} -> {s['passed_b']}",
        file=out,
    )
    if args.csv:
        write_atomic(args.csv, cmp.table.to_csv(index=False), overwrite=args.force)
        print(f"wrote {args.csv}", file=out)
    return 0


def add_score(sub: argparse._SubParsersAction) -> None:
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
    p.add_argument("--window", help="evaluation window: arrival[:BAND] (default), whole, from:T, interval:T0:T1")
    p.add_argument("--max-std", type=float, help="pass threshold on the std deviation, deg (default 3)")
    p.add_argument("--workers", type=int, help="local Dask worker processes (default: CPU count; 0: no Dask)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="use an existing Dask cluster, e.g. tcp://127.0.0.1:8786")
    p.add_argument("--db", default="uuvlab.duckdb", help="results database (default ./uuvlab.duckdb)")
    p.add_argument("--csv", metavar="OUT", help="write one CSV row per run")
    p.add_argument("--html", metavar="OUT", help="write a self-contained HTML scoreboard")
    p.add_argument("--force", action="store_true", help="replace existing --csv / --html outputs")
    p.add_argument("--rescore", action="store_true", help="score again runs already in the database")
    p.add_argument("--no-cache", action="store_true", help="do not use the log layer's cache")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=_cmd_score)


def add_compare(sub: argparse._SubParsersAction) -> None:
    """Register ``uuvlab compare``."""
    p = sub.add_parser("compare", help="compare two scored campaigns run by run")
    p.add_argument("campaign_a", metavar="CAMPAIGN_A")
    p.add_argument("campaign_b", metavar="CAMPAIGN_B")
    p.add_argument("--db", default="uuvlab.duckdb", help="results database (default ./uuvlab.duckdb)")
    p.add_argument("--metric", default="std_deviation_deg", help="figure to compare by (default std_deviation_deg)")
    p.add_argument("--csv", metavar="OUT", help="write the per-run comparison as CSV")
    p.add_argument("--force", action="store_true", help="replace an existing --csv output")
    p.set_defaults(handler=_cmd_compare)


def register(sub: argparse._SubParsersAction) -> None:
    """Both verbs (the entry in ``uuvlab.cli.REGISTRARS``)."""
    add_score(sub)
    add_compare(sub)


__all__: list[str] = ["register", "add_score", "add_compare", "print_table6"]
