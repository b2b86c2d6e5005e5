"""Reading and writing ROS 1 / ROS 2 / MCAP logs (DESIGN 4).

``open_log(path)`` reads any supported log into a ``MissionLog``;
``open_raw(path)`` gives the undecoded messages underneath.
"""

from __future__ import annotations

from .issues import LogIssue
from .mission import LogMeta, MissionLog, TopicInfo, column_dtype, empty_table
from .open import open_log, open_raw, sha256_of
from .topicmap import SignalSource, TopicMap, default_map, guess_map, load_map, parse_map

__all__ = ["open_log", "open_raw", "sha256_of", "MissionLog", "LogMeta", "LogIssue", "TopicInfo",
           "TopicMap", "SignalSource", "default_map", "guess_map", "load_map", "parse_map",
           "column_dtype", "empty_table"]
