"""Message types: rosbags typestores with uuv_msgs registered.

The uuv_msgs definitions ship in ``uuvlab/onboard/msg``; they are written so
that the same text is a valid ROS 1 and ROS 2 definition. ``typestore("ros1")``
resolves ``std_msgs/Header`` to ROS 1's (with ``seq``), ``typestore("ros2")``
to ROS 2's.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Literal

from rosbags.interfaces.typing import Typesdict
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

import uuvlab.onboard

MSG_DIR = Path(uuvlab.onboard.__file__).parent / "msg"
UUV_PACKAGE = "uuv_msgs"

Flavour = Literal["ros1", "ros2"]

_STORES = {"ros1": Stores.ROS1_NOETIC, "ros2": Stores.ROS2_HUMBLE}


@lru_cache(maxsize=1)
def uuv_msg_texts() -> dict[str, str]:
    """The uuv_msgs definitions by ROS 2 style name (``uuv_msgs/msg/Heading``)."""
    return {f"{UUV_PACKAGE}/msg/{p.stem}": p.read_text(encoding="utf-8") for p in sorted(MSG_DIR.glob("*.msg"))}


def uuv_types() -> Typesdict:
    """The uuv_msgs definitions parsed for ``Typestore.register``."""
    out: Typesdict = {}
    for name, text in uuv_msg_texts().items():
        out.update(get_types_from_msg(text, name))
    return out


@lru_cache(maxsize=2)
def typestore(flavour: Flavour) -> Typestore:
    """A typestore of the stock ROS 1 (Noetic) or ROS 2 (Humble) types plus uuv_msgs.

    Cached: treat it as read-only; register extra types on a fresh
    ``rosbags.typesys.get_typestore`` instead.
    """
    store = get_typestore(_STORES[flavour])
    store.register(uuv_types())
    return store


def ros1_name(msgtype: str) -> str:
    """``pkg/msg/Name`` -> ``pkg/Name`` (ROS 1 spelling)."""
    return msgtype.replace("/msg/", "/")
