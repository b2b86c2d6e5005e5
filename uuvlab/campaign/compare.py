"""Two campaigns side by side: the same test matrix under two software versions or settings.

Runs are matched by their run key (the log's path relative to the folder
that was scored; several runs may share a campaign.toml ``case``), so
``uuvlab score v1/ --campaign A`` and ``uuvlab score v2/ --campaign B`` line
up file by file. Per run: the metric in A and B, B - A, and whether B is
better, worse or the same (within ``tolerance``); in aggregate: the means,
the counts, the pass counts (of the matched runs apart from the others).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from uuvlab.metrics.errors import SettingsError

from .errors import StoreError
from .store import latest_per_run

if TYPE_CHECKING:
    from .store import ResultStore

#: An upload's run key: ``<sha256>/name`` (the workspace keeps each upload under its digest).
DIGEST_KEY = re.compile(r"^([0-9a-f]{64})/(.+)$")

#: Metrics a comparison can rank by, and whether a larger value is better.
RANKABLE: dict[str, bool] = {
    "std_deviation_deg": False,
    "max_abs_deviation_deg": False,
    "mean_deviation_deg": False,
    "rms_deviation_deg": False,
    "iae_deg_s": False,
    "settling_time_s": False,
    "overshoot_deg": False,
    "lateral_max_abs_m": False,
    "gt_lateral_max_abs_m": False,
    "saturation_share": False,
    "within_2deg_share": True,
    "within_5deg_share": True,
    "lateral_within_band_share": True,
    "gt_lateral_within_band_share": True,
}


@dataclass(frozen=True, eq=False)
class Comparison:
    """Result of ``compare_campaigns``: ``table`` has one row per run key
    (``run_key, a, b, delta, change, passed_a, passed_b``), ``summary`` the aggregate."""

    campaign_a: str
    campaign_b: str
    metric: str
    table: pd.DataFrame
    summary: dict[str, Any]


def _score(metric: str, value: float) -> float:
    """The value on a lower-is-better scale (|mean|: a mean near zero is what is wanted)."""
    if metric == "mean_deviation_deg":
        return abs(value)
    return -value if RANKABLE[metric] else value


def compare_campaigns(
    store: ResultStore, campaign_a: str, campaign_b: str, metric: str = "std_deviation_deg", tolerance: float = 1e-9
) -> Comparison:
    """Compare two campaigns of ``store`` (a ``ResultStore``) by ``metric``."""
    if metric not in RANKABLE:
        raise SettingsError("metric", f"cannot rank by {metric!r} (one of {', '.join(sorted(RANKABLE))})")
    known = store.campaigns()
    for name in (campaign_a, campaign_b):
        if name not in known:
            raise StoreError(store.path, f"no campaign {name!r} (known: {', '.join(known) or 'none'})")
    a = latest_per_run(store.runs(campaign_a)).set_index("run_key")
    b = latest_per_run(store.runs(campaign_b)).set_index("run_key")
    keys = sorted(set(a.index) | set(b.index))
    rows = []
    for key in keys:
        ra = a.loc[key] if key in a.index else None
        rb = b.loc[key] if key in b.index else None
        va = _value(ra, metric)
        vb = _value(rb, metric)
        if ra is None or rb is None:
            change = "only in A" if rb is None else "only in B"
        elif va is None or vb is None:
            change = "not comparable"
        else:
            d = _score(metric, vb) - _score(metric, va)
            change = "same" if abs(d) <= tolerance else ("better" if d < 0 else "worse")
        rows.append(
            {
                "run_key": key,
                "a": va,
                "b": vb,
                "delta": None if va is None or vb is None else vb - va,
                "change": change,
                "passed_a": _passed(ra),
                "passed_b": _passed(rb),
            }
        )
    table = pd.DataFrame(rows, columns=["run_key", "a", "b", "delta", "change", "passed_a", "passed_b"])
    both = table[table["change"].isin(["better", "worse", "same"])]
    summary = {
        "runs_a": int(len(a)),
        "runs_b": int(len(b)),
        "matched": int(len(both)),
        "better": int((table["change"] == "better").sum()),
        "worse": int((table["change"] == "worse").sum()),
        "same": int((table["change"] == "same").sum()),
        "mean_a": _mean(both["a"]),
        "mean_b": _mean(both["b"]),
        "passed_a": int(table["passed_a"].eq(True).sum()),
        "passed_b": int(table["passed_b"].eq(True).sum()),
        **_split_counts(table, both),
    }
    return Comparison(campaign_a, campaign_b, metric, table, summary)


def _split_counts(table: pd.DataFrame, both: pd.DataFrame) -> dict[str, int]:
    """Pass counts of the matched runs apart from those of the runs only one campaign has.

    ``passed_a`` / ``passed_b`` count every run of A / B; these say how many of
    them are matched runs (``matched_passed_*``) and how many are runs the other
    campaign lacks or cannot be compared (``only_*``, ``only_*_passed``, ``not_comparable``).
    """
    only_a = table[table["change"] == "only in A"]
    only_b = table[table["change"] == "only in B"]
    return {
        "matched_passed_a": int(both["passed_a"].eq(True).sum()),
        "matched_passed_b": int(both["passed_b"].eq(True).sum()),
        "only_a": int(len(only_a)),
        "only_b": int(len(only_b)),
        "only_a_passed": int(only_a["passed_a"].eq(True).sum()),
        "only_b_passed": int(only_b["passed_b"].eq(True).sum()),
        "not_comparable": int((table["change"] == "not comparable").sum()),
    }


def unmatched_text(summary: dict[str, Any]) -> str:
    """The pass counts in words: matched runs first, then the runs only one campaign has."""
    s = summary
    text = (
        f"passed {s['matched_passed_a']} -> {s['matched_passed_b']} of the {s['matched']} matched runs; "
        f"not matched: {s['only_a']} only in A ({s['only_a_passed']} passed), "
        f"{s['only_b']} only in B ({s['only_b_passed']} passed)"
    )
    if s["not_comparable"]:
        text += f", {s['not_comparable']} in both without a figure to compare"
    return text


def _value(row: pd.Series | None, metric: str) -> float | None:
    """The run's figure, None when the run is missing, unscored or has no such figure."""
    if row is None or row["status"] != "ok":
        return None
    v = row[metric]
    return None if v is None or (isinstance(v, float) and math.isnan(v)) or pd.isna(v) else float(v)


def _passed(row: pd.Series | None) -> bool | None:
    """The run's pass flag, None when it has no result."""
    if row is None or row["status"] != "ok" or pd.isna(row["passed"]):
        return None
    return bool(row["passed"])


def _mean(values: pd.Series) -> float | None:
    """Mean of the finite values, None when there is none."""
    v = pd.to_numeric(values, errors="coerce").to_numpy(dtype=float)
    return float(np.nanmean(v)) if np.isfinite(v).any() else None


def split_key(run_key: object) -> tuple[str, str]:
    """(name, digest) of a run key: an upload's ``<sha256>/name.bag`` is shown by its name, the digest apart.

    Any other key is its own name, with no digest ('').
    """
    m = DIGEST_KEY.match(str(run_key))
    return (m.group(2), m.group(1)) if m else (str(run_key), "")
