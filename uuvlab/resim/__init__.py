"""Closed-loop what-if: re-simulate a recorded mission with other settings (issue 13).

The world comes from the log (its recorded scenario, or one reconstructed from its
own data with a yaw model identified from it); the recorded config is run first
(the baseline, which says how far to trust the rest), then the what-if, both
through the real ``uuvlab.onboard`` controller in the simulator's closed loop.

``resim(log, overrides) -> ResimResult``; names are imported on first use.
"""

from __future__ import annotations

from uuvlab.lazy import lazy_exports

_NAMES = {
    "resim": "api",
    "ResimResult": "result",
    "ResimRun": "result",
    "Credibility": "credibility",
    "CLOSE_BOUNDS": "credibility",
    "ResimError": "errors",
    "UnusableLogError": "errors",
    "World": "world",
    "log_of_records": "memlog",
}
__all__ = sorted(_NAMES)
__getattr__ = lazy_exports(__name__, _NAMES, globals())
