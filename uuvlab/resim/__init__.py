"""Closed-loop what-if: re-simulate a recorded mission with other settings (issue 13).

The world comes from the log (its recorded scenario, or one reconstructed from its
own data with a yaw model identified from it); the recorded config is run first
(the baseline, which says how far to trust the rest), then the what-if, both
through the real ``uuvlab.onboard`` controller in the simulator's closed loop.

``resim(log, overrides) -> ResimResult``; names are imported on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from uuvlab.lazy import lazy_exports

if TYPE_CHECKING:  # every name of _EXPORTS, for type checkers; at run time each is imported on first use
    from .api import resim as resim
    from .credibility import CLOSE_BOUNDS as CLOSE_BOUNDS
    from .credibility import Credibility as Credibility
    from .credibility import CredibilityVerdict as CredibilityVerdict
    from .errors import ResimError as ResimError
    from .errors import UnusableLogError as UnusableLogError
    from .memlog import log_of_records as log_of_records
    from .result import ResimResult as ResimResult
    from .result import ResimRun as ResimRun
    from .world import World as World

_EXPORTS = {
    "resim": "api",
    "ResimResult": "result",
    "ResimRun": "result",
    "Credibility": "credibility",
    "CLOSE_BOUNDS": "credibility",
    "CredibilityVerdict": "credibility",
    "ResimError": "errors",
    "UnusableLogError": "errors",
    "World": "world",
    "log_of_records": "memlog",
}
__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS, globals())
