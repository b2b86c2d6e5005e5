"""A log's settings, and the settings that differ between two logs (what ``uuvlab diff A B`` compares).

A log's settings: on a uuvlab log, the controller config it recorded
(``/uuvlab/config``, flattened to ``pid.kp``, ``planner.p_m``, ...) and the
software version; on an ArduPilot log (DataFlash, tlog), its parameters
(``PARM`` / ``PARAM_VALUE``, the last value of each) and its ``firmware``
banner (the first ``ArduSub V...`` text message); a log that records
neither has none.

``diff_logs`` returns a ``SettingsDiff`` (``to_dict`` / ``to_pandas``) for the dashboard,
the report and the ``diff`` verb; ``diff_settings`` compares any two settings mappings
(the campaign layer's two campaigns, ``uuvlab.campaign.diff``, among them).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

#: a setting's value: a number, a text, a flag
Value = float | int | str | bool
Settings = dict[str, Value]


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


def flatten_settings(d: Mapping[str, Any], prefix: str = "") -> Settings:
    """A nested mapping as ``prefix``-ed dotted keys (``{"pid": {"kp": 1}}`` -> ``{"pid.kp": 1}``; lists joined)."""
    out: Settings = {}
    for k, v in d.items():
        if isinstance(v, Mapping):
            out.update(flatten_settings(v, f"{prefix}{k}."))
        elif isinstance(v, (list, tuple)):
            out[f"{prefix}{k}"] = ", ".join(str(x) for x in v)
        elif v is not None:
            out[f"{prefix}{k}"] = v
    return out


def log_settings(path: str | Path) -> tuple[Settings, str]:
    """A log's settings and what they are (``controller config``, ``ArduPilot parameters`` or ``none``)."""
    from .ardulog import read_settings
    from .open import open_log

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
    out = flatten_settings(cfg.to_dict())
    if log.software_version:
        out["software_version"] = log.software_version
    return out, "controller config"


def diff_logs(a: str | Path, b: str | Path) -> SettingsDiff:
    """The settings that differ between the logs ``a`` and ``b`` (any formats)."""
    sa, ka = log_settings(a)
    sb, kb = log_settings(b)
    notes = tuple(f"{p} records no settings" for p, s in ((a, sa), (b, sb)) if not s)
    return diff_settings(sa, sb, names=(str(a), str(b)), kinds=(ka, kb), notes=notes)


__all__ = [
    "Settings",
    "SettingDiff",
    "SettingsDiff",
    "Value",
    "diff_logs",
    "diff_settings",
    "flatten_settings",
    "log_settings",
]
