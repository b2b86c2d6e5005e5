"""Campaign machinery above the metrics: plan and score whole folders of runs in
parallel (Dask), keep the results in an embedded DuckDB store, compare
campaigns, write CSV / HTML scoreboards, and the ``score`` / ``compare`` verbs.

Names are imported on first use, so that ``uuvlab.campaign.cli`` (the
command-line registrar) stays cheap to import.
"""

from __future__ import annotations

from uuvlab.lazy import lazy_exports

_EXPORTS = {
    "StoreError": "errors",
    "DEFAULT_DB": "store",
    "ResultStore": "store",
    "latest_per_run": "store",
    "compare_campaigns": "compare",
    "Comparison": "compare",
    "plan_campaign": "runner",
    "run_campaign": "runner",
    "RunTask": "runner",
}

__all__ = sorted(_EXPORTS)


__getattr__ = lazy_exports(__name__, _EXPORTS, globals())


def __dir__() -> list[str]:
    return sorted(list(globals()) + __all__)
