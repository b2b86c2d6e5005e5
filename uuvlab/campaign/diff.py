"""``uuvlab diff A B``: the settings that differ between two logs, or two campaigns of the store.

A log's settings and the diff of two logs are the log layer's (``uuvlab.logs.settings``).
A campaign's settings: its runs' settings (each log read again from the path stored with
the run), a setting with one value over all runs taking that value and one that varies
listing its values, plus the scoring keys the store holds (``scoring.config_hash``,
``scoring.code_version``). ``diff_campaigns`` returns a ``SettingsDiff`` (``to_dict`` /
``to_pandas``) for the dashboard; the verb prints it.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TextIO

from uuvlab.cliargs import Subparsers
from uuvlab.errors import UuvlabError
from uuvlab.logs.settings import Settings, SettingsDiff, Value, diff_logs, diff_settings, flatten_settings, log_settings
from uuvlab.metrics.format import fmt_exact


class DiffError(UuvlabError):
    """Two things that cannot be compared: a path that is no log, a campaign the store lacks."""


def campaign_settings(db: str | Path, campaign: str) -> tuple[Settings, list[str]]:
    """A campaign's settings from the store (its runs' logs read again) and notes on runs not readable."""
    from uuvlab.logs.errors import LogError

    from .store import ResultStore, latest_per_run

    with ResultStore(db, read_only=True) as store:
        if campaign not in store.campaigns():
            known = ", ".join(store.campaigns()) or "none"
            raise DiffError(f"{db}: no campaign {campaign!r} in the store (campaigns: {known})")
        runs = latest_per_run(store.runs(campaign))
    values: dict[str, set[Value]] = {}
    notes: list[str] = []
    for row in runs.itertuples():
        for key in ("config_hash", "code_version"):
            values.setdefault(f"scoring.{key}", set()).add(str(getattr(row, key)))
        # What the hash stands for (window, thresholds, bands), as each run was scored with it.
        for k, v in _scoring_settings(getattr(row, "score_json", None)).items():
            values.setdefault(k, set()).add(v)
        try:
            s, _ = log_settings(str(row.path))
        except LogError as err:
            notes.append(f"{campaign}: run {row.run_key} not read again ({err})")
            continue
        for k, v in s.items():
            values.setdefault(k, set()).add(v)
    out: Settings = {
        k: next(iter(v)) if len(v) == 1 else "varies: " + " | ".join(sorted(map(str, v))) for k, v in values.items()
    }
    return out, notes


def _scoring_settings(score_json: object) -> Settings:
    """The ``settings`` a stored score was made with, flattened under ``scoring.``; {} if none."""
    if not isinstance(score_json, str):
        return {}
    try:
        settings = json.loads(score_json).get("settings")
    except (ValueError, AttributeError):
        return {}
    return flatten_settings(settings, "scoring.") if isinstance(settings, dict) else {}


def diff_campaigns(db: str | Path, a: str, b: str) -> SettingsDiff:
    """The settings that differ between campaigns ``a`` and ``b`` of the store ``db``."""
    sa, na = campaign_settings(db, a)
    sb, nb = campaign_settings(db, b)
    return diff_settings(sa, sb, names=(a, b), kinds=("campaign", "campaign"), notes=tuple(na + nb))


def _shown(v: Value | None) -> str:
    return fmt_exact(v)  # a float32 parameter at its shortest form: 0.0036, not 0.00359999994


def format_diff(d: SettingsDiff) -> str:
    """The diff as text: a header, one line per differing setting, the count of equal ones."""
    lines = [f"A: {d.a} ({d.a_kind})", f"B: {d.b} ({d.b_kind})"]
    lines += [f"note: {n}" for n in d.notes]
    if d.differences:
        w = max(len("setting"), *(len(x.name) for x in d.differences))
        wa = max(len("A"), *(len(_shown(x.a)) for x in d.differences))
        lines.append(f"{'setting':<{w}}  {'A':>{wa}}  B")
        lines += [f"{x.name:<{w}}  {_shown(x.a):>{wa}}  {_shown(x.b)}" for x in d.differences]
    lines.append(f"{len(d.differences)} setting(s) differ, {d.same} the same")
    return "\n".join(lines) + "\n"


def run_diff(a: str, b: str, db: str, out: TextIO) -> int:
    """Diff two logs (both paths exist) or two campaigns of ``db``; print it; 0 when identical, else 1."""
    if Path(a).exists() and Path(b).exists():
        d = diff_logs(a, b)
    elif Path(a).exists() or Path(b).exists():
        missing = b if Path(a).exists() else a
        raise DiffError(f"{missing}: no such log (give two logs, or two campaign names of --db)")
    else:
        if not Path(db).exists():
            raise DiffError(f"{a}, {b}: neither is a log, and there is no results database {db} for campaigns")
        d = diff_campaigns(db, a, b)
    out.write(format_diff(d))
    return 0 if d.identical else 1


def _cmd(args: argparse.Namespace) -> int:
    return run_diff(args.a, args.b, args.db, sys.stdout)


def register(sub: Subparsers) -> None:
    """Register ``uuvlab diff``."""
    from .store import DEFAULT_DB

    p = sub.add_parser(
        "diff",
        help="list the settings that differ between two logs (config / ArduPilot parameters) or two campaigns",
        description="Exit status: 0 when no setting differs, 1 when some do, 2 on an error.",
    )
    p.add_argument("a", help="a log, or a campaign name in --db")
    p.add_argument("b", help="a log, or a campaign name in --db")
    p.add_argument("--db", default=DEFAULT_DB, help=f"results database for campaigns (default ./{DEFAULT_DB})")
    p.set_defaults(handler=_cmd)


__all__ = ["DiffError", "campaign_settings", "diff_campaigns", "format_diff", "run_diff"]
