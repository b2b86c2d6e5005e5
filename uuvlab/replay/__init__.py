"""Deterministic replay of recorded logs through uuvlab.onboard (DESIGN 6).

``replay(log)`` feeds the recorded sonar, compass and target streams to a
fresh ``HeadingController`` built from the recorded config (or a given one,
or the recorded one with ``overrides``: what-if), and compares the re-run
plans, controls and thrust commands with the recorded ones. Names are
imported on first use, so the CLI stays light.
"""

from __future__ import annotations

from uuvlab.lazy import lazy_exports

_NAMES = {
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
}
__all__ = sorted(_NAMES)
__getattr__ = lazy_exports(__name__, _NAMES, globals())
