"""Live closed-loop runs: the onboard package as a ROS 1 node against a real master (``uuvlab live-test``)."""

from __future__ import annotations

from uuvlab.lazy import lazy_exports

_NAMES = {"live_test": "run", "LiveRun": "run", "LiveError": "session", "RECORDED_TOPICS": "run"}
__all__ = sorted(_NAMES)
__getattr__ = lazy_exports(__name__, _NAMES, globals())
