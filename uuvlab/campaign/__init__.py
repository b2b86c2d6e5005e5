"""Campaign machinery above the metrics: plan and score whole folders of runs in
parallel (Dask), keep the results in an embedded DuckDB store, compare
campaigns, write CSV / HTML scoreboards, and the ``score`` / ``compare`` verbs.

Modules: ``plan`` (folders, globs, campaign.toml -> ``RunTask``s), ``runner``
(score them, locally or on Dask, into the store), ``store`` (DuckDB),
``verdict`` (the one PASS / FAIL / ERROR rule), ``report`` (CSV, HTML),
``compare`` (two campaigns run by run), ``cli`` (the verbs).

Names are imported on first use, so that ``uuvlab.campaign.cli`` (the
command-line registrar) stays cheap to import.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from uuvlab.lazy import lazy_exports

if TYPE_CHECKING:  # every name of _EXPORTS, for type checkers; at run time each is imported on first use
    from .compare import Comparison as Comparison
    from .compare import compare_campaigns as compare_campaigns
    from .errors import StoreError as StoreError
    from .plan import RunTask as RunTask
    from .plan import find_runs as find_runs
    from .plan import plan_campaign as plan_campaign
    from .runner import CampaignResult as CampaignResult
    from .runner import run_campaign as run_campaign
    from .store import DEFAULT_DB as DEFAULT_DB
    from .store import ResultStore as ResultStore
    from .store import latest_per_run as latest_per_run
    from .verdict import RunVerdict as RunVerdict

_EXPORTS = {
    "StoreError": "errors",
    "DEFAULT_DB": "store",
    "ResultStore": "store",
    "latest_per_run": "store",
    "compare_campaigns": "compare",
    "Comparison": "compare",
    "find_runs": "plan",
    "plan_campaign": "plan",
    "RunTask": "plan",
    "run_campaign": "runner",
    "CampaignResult": "runner",
    "RunVerdict": "verdict",
}

__all__ = sorted(_EXPORTS)


__getattr__ = lazy_exports(__name__, _EXPORTS, globals())


def __dir__() -> list[str]:
    return sorted(list(globals()) + __all__)
