"""``uuvlab diff A B``: the settings that differ between two logs, or two campaigns of the store.

A log's settings: on a uuvlab log, the controller config it recorded
(``/uuvlab/config``, flattened to ``pid.kp``, ``planner.p_m``, ...) and the
software version; on an ArduPilot log (DataFlash, tlog), its parameters
(``PARM`` / ``PARAM_VALUE``, the last value of each) and its ``firmware``
banner (the first ``ArduSub V...`` text message); a log that records
neither has none. A campaign's settings: its runs' settings (each log read
again from the path stored with the run), a setting with one value over all
runs taking that value and one that varies listing its values, plus the
scoring keys the store holds (``scoring.config_hash``, ``scoring.code_version``).

``diff_logs`` / ``diff_campaigns`` return a ``SettingsDiff`` (``to_dict`` /
``to_pandas``) for the dashboard; the verb prints it.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from uuvlab.cliargs import Subparsers
from uuvlab.errors import UuvlabError

if TYPE_CHECKING:
    import pandas as pd

#: a setting's value: a number, a text, a flag
Value = float | int | str | bool
Settings = dict[str, Value]


class DiffError(UuvlabError):
    """Two things that cannot be compared: a path that is no log, a campaign the store lacks."""


@dataclass(frozen=True)
class SettingDiff:
    """One setting that differs: its values in A and B (None: absent on that side)."""

    name: str
    a: Value | None
    b: Value | None


@dataclass(frozen=True)
class SettingsDiff:
    """The settings of A and B compared: what differs, and how many are the same."""

    a: str
    b: str
    #: what each side's settings are ("controller config", "ArduPilot parameters", "campaign", "none")
    a_kind: str
    b_kind: str
    differences: tuple[SettingDiff, ...]
    same: int
    notes: tuple[str, ...] = field(default=())

    @property
    def identical(self) -> bool:
        """No setting differs."""
        return not self.differences

    def to_dict(self) -> dict[str, Any]:
        """Plain, JSON-ready dict."""
        return {
            "a": self.a,
            "b": self.b,
            "a_kind": self.a_kind,
            "b_kind": self.b_kind,
            "same": self.same,
            "differences": [{"name": d.name, "a": d.a, "b": d.b} for d in self.differences],
            "notes": list(self.notes),
        }

    def to_pandas(self) -> pd.DataFrame:
        """One row per differing setting: ``setting``, ``a``, ``b`` (None where absent)."""
        import pandas as pd

        rows = [(d.name, d.a, d.b) for d in self.differences]
        return pd.DataFrame(rows, columns=["setting", "a", "b"], dtype=object)


def _equal(x: Value, y: Value) -> bool:
    """Numbers by value (1 == 1.0; NaN == NaN: both unset), flags and texts as they are."""
    if isinstance(x, bool | str) or isinstance(y, bool | str):
        return type(x) is type(y) and x == y
    fx, fy = float(x), float(y)
    return fx == fy or (math.isnan(fx) and math.isnan(fy))


def diff_settings(
    a: Mapping[str, Value],
    b: Mapping[str, Value],
    *,
    names: tuple[str, str] = ("A", "B"),
    kinds: tuple[str, str] = ("", ""),
    notes: tuple[str, ...] = (),
) -> SettingsDiff:
    """Compare two settings mappings; ``names`` and ``kinds`` label the two sides."""
    out: list[SettingDiff] = []
    same = 0
    for name in sorted(set(a) | set(b)):
        va, vb = a.get(name), b.get(name)
        if va is not None and vb is not None and _equal(va, vb):
            same += 1
        else:
            out.append(SettingDiff(name, va, vb))
    return SettingsDiff(names[0], names[1], kinds[0], kinds[1], tuple(out), same, tuple(notes))


def _flatten(d: Mapping[str, Any], prefix: str = "") -> Settings:
    out: Settings = {}
    for k, v in d.items():
        if isinstance(v, Mapping):
            out.update(_flatten(v, f"{prefix}{k}."))
        elif isinstance(v, (list, tuple)):
            out[f"{prefix}{k}"] = ", ".join(str(x) for x in v)
        elif v is not None:
            out[f"{prefix}{k}"] = v
    return out


def log_settings(path: str | Path) -> tuple[Settings, str]:
    """A log's settings and what they are (``controller config``, ``ArduPilot parameters`` or ``none``)."""
    from uuvlab.logs import open_log
    from uuvlab.logs.ardusub import read_settings

    params, firmware = read_settings(path)
    if params or firmware:
        out: Settings = dict(params)
        if firmware:
            out["firmware"] = firmware
        return out, "ArduPilot parameters"
    log = open_log(path)
    cfg = log.controller_config()
    if cfg is None:
        return {}, "none"
    out = _flatten(cfg.to_dict())
    if log.software_version:
        out["software_version"] = log.software_version
    return out, "controller config"


def diff_logs(a: str | Path, b: str | Path) -> SettingsDiff:
    """The settings that differ between the logs ``a`` and ``b`` (any formats)."""
    sa, ka = log_settings(a)
    sb, kb = log_settings(b)
    notes = tuple(f"{p} records no settings" for p, s in ((a, sa), (b, sb)) if not s)
    return diff_settings(sa, sb, names=(str(a), str(b)), kinds=(ka, kb), notes=notes)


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
    return _flatten(settings, "scoring.") if isinstance(settings, dict) else {}


def diff_campaigns(db: str | Path, a: str, b: str) -> SettingsDiff:
    """The settings that differ between campaigns ``a`` and ``b`` of the store ``db``."""
    sa, na = campaign_settings(db, a)
    sb, nb = campaign_settings(db, b)
    return diff_settings(sa, sb, names=(a, b), kinds=("campaign", "campaign"), notes=tuple(na + nb))


def _shown(v: Value | None) -> str:
    if v is None:
        return "(missing)"
    if isinstance(v, float):
        return f"{v:.9g}"
    return str(v)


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


__all__ = ["SettingDiff", "SettingsDiff", "DiffError", "diff_logs", "diff_campaigns", "diff_settings", "log_settings"]
