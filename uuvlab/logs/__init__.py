"""Reading and writing ROS 1 / ROS 2 / MCAP logs (DESIGN 4).

``open_log(path)`` reads any supported log into a ``MissionLog``;
``open_raw(path)`` gives the undecoded messages underneath. Names are
imported on first use, so ``uuvlab.logs.contract`` (and the CLI) stay light.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from uuvlab.lazy import lazy_exports

if TYPE_CHECKING:  # every name of _EXPORTS, for type checkers; at run time each is imported on first use
    from .guess import guess_map as guess_map
    from .issues import LogIssue as LogIssue
    from .model import LogMeta as LogMeta
    from .model import MissionLog as MissionLog
    from .model import TopicInfo as TopicInfo
    from .model import column_dtype as column_dtype
    from .model import empty_table as empty_table
    from .open import open_log as open_log
    from .open import sha256_of as sha256_of
    from .readers.registry import open_raw as open_raw
    from .topicmap import SignalSource as SignalSource
    from .topicmap import TopicMap as TopicMap
    from .topicmap import default_map as default_map
    from .topicmap import load_map as load_map
    from .topicmap import parse_map as parse_map

_EXPORTS = {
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

__all__ = sorted(_EXPORTS)


__getattr__ = lazy_exports(__name__, _EXPORTS, globals())
