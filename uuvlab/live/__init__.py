"""Live closed-loop runs: the onboard package as a ROS 1 node against a real master, or a ROS 2 node on a real graph (``uuvlab live-test``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from uuvlab.lazy import lazy_exports

if TYPE_CHECKING:  # every name of _EXPORTS, for type checkers; at run time each is imported on first use
    from .run import RECORDED_TOPICS as RECORDED_TOPICS
    from .run import LiveRun as LiveRun
    from .run import live_test as live_test
    from .run2 import live_test_ros2 as live_test_ros2
    from .session import LiveError as LiveError

_EXPORTS = {
    "live_test": "run",
    "live_test_ros2": "run2",
    "LiveRun": "run",
    "LiveError": "session",
    "RECORDED_TOPICS": "run",
}
__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS, globals())
