"""An isolated ROS 2 graph per run: a free ROS_DOMAIN_ID, discovery on this host only.

Fast DDS discovers participants on UDP ports derived from the domain
(7400 + 250 * domain, the participant ports above it): a domain none of whose
first ports is bound on this machine has no other graph in it, so two runs (or
a test suite and a developer's own ROS 2) never see each other's topics.
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` keeps discovery on 127.0.0.1.
"""

from __future__ import annotations

import os
import random
import socket

#: Fast DDS's port formula: PB + DG * domain (+ d0..d3 offsets and 2 per participant).
_PORT_BASE = 7400
_DOMAIN_GAIN = 250
#: Domains 0-101 are often used by hand and 215-232 leave too few ports below 65535;
#: the rest is what runs pick from.
_DOMAINS = range(102, 215)
#: The discovery ports of the first participants of a domain (multicast, then unicast 0..9).
_FIRST_PORTS = (0, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29)


def _port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def free_domain_id(rng: random.Random | None = None) -> int:
    """A ROS 2 domain no participant on this machine is using now (random among the free ones)."""
    domains = list(_DOMAINS)
    (rng or random.Random()).shuffle(domains)
    for domain in domains:
        base = _PORT_BASE + _DOMAIN_GAIN * domain
        if all(_port_free(base + offset) for offset in _FIRST_PORTS):
            return domain
    raise RuntimeError("no free ROS 2 domain on this machine")


def ros2_env(domain: int, ros_home: str, base: dict[str, str] | None = None) -> dict[str, str]:
    """The environment of a process on the isolated graph ``domain`` (logs under ``ros_home``)."""
    env = dict(os.environ if base is None else base)
    env.update(
        ROS_DOMAIN_ID=str(domain),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        ROS_HOME=ros_home,
        ROS_LOG_DIR=os.path.join(ros_home, "log"),
        RMW_IMPLEMENTATION="rmw_fastrtps_cpp",
        PYTHONUNBUFFERED="1",
    )
    env.pop("ROS_STATIC_PEERS", None)
    return env
