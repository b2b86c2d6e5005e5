"""The committed sample datasets: ``python -m uuvlab.datasets [ROOT]`` (``make datasets``).

Every dataset is a named scenario with a fixed seed, written by
``uuvlab.logs.writers`` in a chosen format, read back with ``uuvlab.logs.open_log``
and scored with ``uuvlab.metrics.score_run`` (Table 6 over the default window:
from the first compass reading within 2 deg of the target to the end). The
script also measures what Table 5's gains do at each compass rate. It writes
``ROOT/README.md`` with all the figures, so the README always matches the logs.

Regeneration is deterministic in content (same records, same decoded
messages). Each log is written beside its final name and moved into place
only when complete; an old log of the same name is replaced.
"""

from __future__ import annotations

from .catalogue import CAMPAIGN_WINDOW_FROM_S, DATASETS, FROM_S, RATE_STUDY, RATE_STUDY_SCALES, Dataset
from .generate import generate, main, rate_study
from .readme import render_campaign, render_readme

__all__ = [
    "CAMPAIGN_WINDOW_FROM_S",
    "DATASETS",
    "FROM_S",
    "RATE_STUDY",
    "RATE_STUDY_SCALES",
    "Dataset",
    "generate",
    "main",
    "rate_study",
    "render_campaign",
    "render_readme",
]
