"""Reading and writing ROS 1 / ROS 2 / MCAP logs (DESIGN 4).

``open_log(path)`` reads any supported log into a ``MissionLog``;
``open_raw(path)`` gives the undecoded messages underneath. Names are
imported on first use, so ``uuvlab.logs.contract`` (and the CLI) stay light.
"""

from __future__ import annotations

from uuvlab.lazy import lazy_exports

_LAZY = {
    "LogIssue": "issues",
    "LogMeta": "model",
    "MissionLog": "model",
    "TopicInfo": "model",
    "column_dtype": "model",
    "empty_table": "model",
    "open_log": "open",
    "open_raw": "readers.registry",
    "sha256_of": "open",
    "SignalSource": "topicmap",
    "TopicMap": "topicmap",
    "default_map": "topicmap",
    "guess_map": "guess",
    "load_map": "topicmap",
    "parse_map": "topicmap",
}

__all__ = sorted(_LAZY)


__getattr__ = lazy_exports(__name__, _LAZY, globals())
