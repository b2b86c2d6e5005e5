"""Live runs for the tests: the real master, recorder and both nodes, watched through /proc.

Every process a live run starts has ``ROS_HOME`` in a ``uuvlab-live-`` folder;
that marker finds them (and only them) in /proc, so the tests can check that
all four kinds ran, talked only over 127.0.0.1, and are gone afterwards.
"""

from __future__ import annotations

import os
import socket
import struct
import subprocess
import threading
import time
import urllib.parse
import xmlrpc.client
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from uuvlab.live.run import RECORDER, SYSTEM_PYTHON

MARKER = "uuvlab-live-"
KINDS = {
    "master": "rosmaster",
    "recorder": RECORDER,
    "heading node": "uuvlab.onboard.ros1_node",
    "vehicle node": "uuvlab.live.ros_vehicle",
}


def have_ros() -> str:
    """Empty when the system ROS tools are here, else what is missing."""
    for tool in (RECORDER, SYSTEM_PYTHON, "/usr/bin/rosmaster"):
        if not os.access(tool, os.X_OK):
            return f"{tool} missing"
    probe = subprocess.run(
        [SYSTEM_PYTHON, "-c", "import rospy, genpy, sensor_msgs.msg, rosgraph_msgs.msg, numpy"],
        capture_output=True,
        timeout=60,
    )
    return "" if probe.returncode == 0 else "python3-rospy / python3-sensor-msgs / python3-numpy missing"


@pytest.fixture(scope="session")
def ros() -> None:
    missing = have_ros()
    if missing:
        pytest.skip(f"{missing}: `make setup` installs the system packages (scripts/system-packages.txt)")


def _read(path: str) -> bytes:
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError:
        return b""


def _descendants(root: int) -> set[int]:
    """The pids of every process below ``root`` (from /proc/*/stat's parent pids)."""
    children: dict[int, list[int]] = {}
    for name in os.listdir("/proc"):
        if name.isdigit():
            stat = _read(f"/proc/{name}/stat")
            # "pid (comm) state ppid ...": comm may hold spaces and parentheses, so split after the last ')'
            rest = stat[stat.rfind(b")") + 2 :].split()
            if len(rest) > 1:
                children.setdefault(int(rest[1]), []).append(int(name))
    found: set[int] = set()
    todo = [root]
    while todo:
        for child in children.get(todo.pop(), []):
            if child not in found:
                found.add(child)
                todo.append(child)
    return found


def live_processes() -> dict[int, dict[str, str]]:
    """pid -> {"cmdline", ROS_* variables} of every running process a live run of this test
    process started: the machine is shared, and other live runs (other engineers', a load
    script's) carry the same marker."""
    found: dict[int, dict[str, str]] = {}
    mine = _descendants(os.getpid())
    for name in os.listdir("/proc"):
        if not name.isdigit() or int(name) not in mine:
            continue
        env = _read(f"/proc/{name}/environ")
        if MARKER.encode() not in env:
            continue
        variables = dict(item.split(b"=", 1) for item in env.split(b"\0") if b"=" in item)
        if MARKER.encode() not in variables.get(b"ROS_HOME", b""):
            continue
        info = {k.decode(): v.decode("utf-8", "replace") for k, v in variables.items() if k.startswith(b"ROS_")}
        info["cmdline"] = _read(f"/proc/{name}/cmdline").replace(b"\0", b" ").decode("utf-8", "replace")
        found[int(name)] = info
    return found


def _socket_inodes(pid: int) -> set[str]:
    inodes = set()
    try:
        fds = os.listdir(f"/proc/{pid}/fd")
    except OSError:
        return inodes
    for fd in fds:
        try:
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    return inodes


def _addr(hex_addr: str) -> tuple[str, int]:
    ip, port = hex_addr.split(":")
    raw = bytes.fromhex(ip)
    if len(raw) == 4:
        return socket.inet_ntop(socket.AF_INET, raw[::-1]), int(port, 16)
    # IPv6 in /proc is four little-endian 32-bit words.
    words = struct.unpack("<4I", raw)
    return socket.inet_ntop(socket.AF_INET6, struct.pack(">4I", *words)), int(port, 16)


LISTEN = "0A"
ESTABLISHED = "01"


@dataclass(frozen=True)
class Sock:
    """One socket of a live-run process, as /proc/net shows it."""

    kind: str
    table: str
    local: str
    local_port: int
    remote: str
    state: str


def inet_sockets() -> dict[str, tuple[str, str, int, str, str]]:
    """inode -> (table, local address, local port, remote address, state) for every TCP/UDP socket."""
    out: dict[str, tuple[str, str, int, str, str]] = {}
    for table in ("tcp", "tcp6", "udp", "udp6"):
        lines = _read(f"/proc/net/{table}").decode().splitlines()[1:]
        for line in lines:
            parts = line.split()
            if len(parts) > 9:
                local, lport = _addr(parts[1])
                remote, _rport = _addr(parts[2])
                out[parts[9]] = (table, local, lport, remote, parts[3])
    return out


@dataclass
class Watch:
    """What the /proc watcher saw while a live run went on."""

    kinds: dict[str, set[int]] = field(default_factory=dict)
    env: dict[int, dict[str, str]] = field(default_factory=dict)
    sockets: set[Sock] = field(default_factory=set)
    recorder_api_port: int = 0  # the port of the recorder's XML-RPC URI, as the master has it


class Watcher:
    """Polls /proc in a thread while a live run goes on."""

    def __init__(self) -> None:
        self.seen = Watch()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)

    def __enter__(self) -> Watch:
        self._thread.start()
        return self.seen

    def __exit__(self, *exc: Any) -> None:
        self._stop.set()
        self._thread.join(10)

    def _loop(self) -> None:
        while not self._stop.is_set():
            procs = live_processes()
            sockets = inet_sockets() if procs else {}
            for pid, info in procs.items():
                kind = next((k for k, needle in KINDS.items() if needle in info["cmdline"]), None)
                if kind is None:
                    continue
                self.seen.kinds.setdefault(kind, set()).add(pid)
                self.seen.env[pid] = info
                for inode in _socket_inodes(pid):
                    if inode in sockets:
                        self.seen.sockets.add(Sock(kind, *sockets[inode]))
                if kind == "recorder" and not self.seen.recorder_api_port:
                    self.seen.recorder_api_port = _api_port(info["ROS_MASTER_URI"], "/uuvlab_recorder")
            self._stop.wait(0.1)


def _api_port(master_uri: str, node: str) -> int:
    try:
        code, _msg, uri = xmlrpc.client.ServerProxy(master_uri).lookupNode("/test_watch", node)
    except (OSError, xmlrpc.client.Error):
        return 0
    return int(urllib.parse.urlsplit(uri).port or 0) if code == 1 else 0


@pytest.fixture(autouse=True)
def nothing_left_running() -> Iterator[None]:
    """Every live test leaves no master, recorder or node behind."""
    before = set(live_processes())
    yield
    deadline = time.monotonic() + 5.0
    left = {p: i for p, i in live_processes().items() if p not in before}
    while left and time.monotonic() < deadline:
        time.sleep(0.1)
        left = {p: i for p, i in live_processes().items() if p not in before}
    assert not left, f"left running: {[i['cmdline'] for i in left.values()]}"


def read_topic(bag: Path, topic: str) -> list[tuple[int, Any]]:
    """(log time ns, message) of one topic, decoded by rosbags from the bag's own definitions."""
    from rosbags.highlevel import AnyReader

    from uuvlab.logs.types import typestore

    with AnyReader([bag], default_typestore=typestore("ros1")) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        return [(t, reader.deserialize(raw, c.msgtype)) for c, t, raw in reader.messages(connections=conns)]
