"""Deterministic replay of recorded logs through uuvlab.onboard (DESIGN 6).

``replay(log)`` feeds the recorded sonar, compass and target streams to a
fresh ``HeadingController`` built from the recorded config (or a given one,
or the recorded one with ``overrides``: what-if), and compares the re-run
plans, controls and thrust commands with the recorded ones. Names are
imported on first use, so the CLI stays light.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from uuvlab.lazy import lazy_exports

if TYPE_CHECKING:  # every name of _EXPORTS, for type checkers; at run time each is imported on first use
    from .api import Rerun as Rerun
    from .api import compare as compare
    from .api import replay as replay
    from .api import rerun as rerun
    from .api import sweep as sweep
    from .comparison import DIVERGED as DIVERGED
    from .comparison import IDENTICAL as IDENTICAL
    from .comparison import NOTHING_TO_COMPARE as NOTHING_TO_COMPARE
    from .comparison import WITHIN_TOLERANCE as WITHIN_TOLERANCE
    from .comparison import Divergence as Divergence
    from .comparison import ReplayVerdict as ReplayVerdict
    from .comparison import SignalComparison as SignalComparison
    from .errors import ReplayError as ReplayError
    from .events import build_events as build_events
    from .result import ReplayResult as ReplayResult

_EXPORTS = {
    "replay": "api",
    "rerun": "api",
    "compare": "api",
    "sweep": "api",
    "Rerun": "api",
    "ReplayResult": "result",
    "ReplayError": "errors",
    "build_events": "events",
    "Divergence": "comparison",
    "SignalComparison": "comparison",
    "DIVERGED": "comparison",
    "IDENTICAL": "comparison",
    "NOTHING_TO_COMPARE": "comparison",
    "WITHIN_TOLERANCE": "comparison",
    "ReplayVerdict": "comparison",
}
__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS, globals())
