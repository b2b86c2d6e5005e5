"""The processes of a live run: started in their own sessions, watched, stopped in order.

Also the few XML-RPC calls to the master the run needs. Everything runs on
127.0.0.1 with ``ROS_HOME`` in the run's work folder (how the tests find the
processes, and why nothing of a run outlives it unnoticed).
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import time
import xmlrpc.client
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from uuvlab.errors import UuvlabError

HOST = "127.0.0.1"
CALLER = "/uuvlab_live_test"
REPO_ROOT = str(Path(__file__).resolve().parents[2])


class LiveError(UuvlabError):
    """A live run that could not be carried out; names the step and the process that failed."""


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((HOST, 0))
        return int(s.getsockname()[1])


def ros_env(port: int, ros_home: str) -> dict[str, str]:
    """The environment of every ROS process: loopback only, logs in ``ros_home``."""
    env = dict(os.environ)
    for key in ("ROS_IPV6", "ROS_NAMESPACE"):
        env.pop(key, None)
    env.update(
        {
            "ROS_MASTER_URI": f"http://{HOST}:{port}/",
            "ROS_IP": HOST,
            "ROS_HOSTNAME": HOST,
            "ROS_HOME": ros_home,
            "ROS_LOG_DIR": os.path.join(ros_home, "log"),
            "PYTHONPATH": REPO_ROOT + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else ""),
            "PYTHONUNBUFFERED": "1",
            "PYTHONDONTWRITEBYTECODE": "1",
            # genpy writes the generated uuv_msgs modules to a temp folder: keep it inside ours.
            "TMPDIR": ros_home,
        }
    )
    return env


class ChildProcess:
    """One child process, its log file and how to stop it."""

    def __init__(self, name: str, argv: Sequence[str], env: dict[str, str], log_dir: str) -> None:
        self.name = name
        self.log_path = os.path.join(log_dir, name + ".log")
        self._log = open(self.log_path, "wb")
        try:
            # Own session: a Ctrl-C at the terminal reaches us, and we stop the children in order.
            self.popen = subprocess.Popen(
                list(argv),
                env=env,
                stdout=self._log,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                start_new_session=True,
            )
        except OSError as err:
            self._log.close()
            raise LiveError(f"cannot start the {name} ({argv[0]}): {err}") from err

    @property
    def pid(self) -> int:
        """The child's process id (also its process group: it leads its own session)."""
        return self.popen.pid

    def tail(self, lines: int = 3) -> str:
        """The last ``lines`` non-empty lines of its log, joined by `` | `` (for error messages)."""
        try:
            with open(self.log_path, "rb") as fh:
                text = fh.read().decode("utf-8", "replace")
        except OSError:
            return ""
        kept = [ln.strip() for ln in text.splitlines() if ln.strip()]
        return " | ".join(kept[-lines:])

    def stop(self, sig: int, grace_s: float) -> int | None:
        """Send ``sig``; escalate to SIGTERM then SIGKILL if the process outlives its grace."""
        p = self.popen
        for s, wait_s in ((sig, grace_s), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
            if p.poll() is not None:
                break
            try:
                p.send_signal(s)
            except ProcessLookupError:
                break
            try:
                p.wait(timeout=wait_s)
            except subprocess.TimeoutExpired:
                continue
        code = p.poll()
        self._log.close()
        return code


def master_proxy(port: int) -> xmlrpc.client.ServerProxy:
    """The XML-RPC proxy of the master on ``port``."""
    return xmlrpc.client.ServerProxy(f"http://{HOST}:{port}/")


def ros_call(proxy: Any, method: str, *args: Any) -> Any:
    """One ROS XML-RPC call; None when it fails or answers with an error code."""
    try:
        code, _msg, value = getattr(proxy, method)(CALLER, *args)
    except (OSError, xmlrpc.client.Error):
        return None
    return value if code == 1 else None


def recorder_missing(port: int, node: str, topics: Sequence[str]) -> list[str]:
    """Topics the recorder has no live inbound connection on yet."""
    uri = ros_call(master_proxy(port), "lookupNode", node)
    if not uri:
        return list(topics)
    info = ros_call(xmlrpc.client.ServerProxy(uri), "getBusInfo") or []
    have = {entry[4] for entry in info if len(entry) > 5 and entry[2] == "i" and entry[5]}
    return [t for t in topics if t not in have]


def recorder_counts(port: int, node: str) -> dict[str, int]:
    """Messages the recorder has received so far, per topic (its ``getBusStats``; {} when it cannot say).

    roscpp answers ``[publish, subscribe, service]`` statistics, a subscription's as
    ``[topic, [[connection, bytes, messages, drops, connected], ...]]``.
    """
    uri = ros_call(master_proxy(port), "lookupNode", node)
    if not uri:
        return {}
    try:
        stats: Any = xmlrpc.client.ServerProxy(uri).getBusStats(CALLER)
    except (OSError, xmlrpc.client.Error):
        return {}
    if not isinstance(stats, list):
        return {}
    if len(stats) == 3 and isinstance(stats[0], int):  # the usual [code, message, value] form
        stats = stats[2] if stats[0] == 1 else []
    if len(stats) < 2:
        return {}
    counts: dict[str, int] = {}
    for entry in stats[1]:
        if len(entry) == 2:
            counts[entry[0]] = sum(int(conn[2]) for conn in entry[1] if len(conn) > 2)
    return counts


#: Who is stopped in which order, with which signal, and how long each may take before
#: escalation: the recorder first (SIGINT closes the bag) so it gets every message the
#: nodes sent, the master last so the others can still unregister.
SHUTDOWN_ORDER: tuple[tuple[str, int, float], ...] = (
    ("recorder", signal.SIGINT, 15.0),
    ("heading node", signal.SIGINT, 5.0),
    ("vehicle node", signal.SIGINT, 5.0),
    ("master", signal.SIGTERM, 5.0),
)


class Session:
    """The processes of one live run, their work folder and the run's wall-time bound."""

    def __init__(self, port: int, work: str, timeout_s: float) -> None:
        self.port = port
        self.work = work
        self.env = ros_env(port, work)
        self.timeout_s = timeout_s
        self.started = time.monotonic()
        self.deadline = self.started + timeout_s
        self.procs: dict[str, ChildProcess] = {}

    def start(self, name: str, log_name: str, argv: Sequence[str]) -> None:
        """Start one child (its output in ``log_name``.log in the work folder)."""
        self.procs[name] = ChildProcess(log_name, argv, self.env, self.work)

    def master_call(self, method: str, *args: Any) -> Any:
        """One XML-RPC call to the master; None when it fails."""
        return ros_call(master_proxy(self.port), method, *args)

    def set_param(self, name: str, value: Any, what: str) -> None:
        """Set a parameter on the master; LiveError naming ``what`` when it cannot be set."""
        if self.master_call("setParam", name, value) is None:
            raise LiveError(f"cannot set {what} on the master")

    def check_alive(self, step: str) -> None:
        """LiveError when a child has exited or the wall-time bound has passed."""
        for name, proc in self.procs.items():
            code = proc.popen.poll()
            if code is not None:
                raise LiveError(f"{step}: the {name} exited with status {code}: {proc.tail()}")
        if time.monotonic() > self.deadline:
            raise LiveError(f"{step}: not done within the {self.timeout_s:g} s wall-time bound")

    def wait_for(self, step: str, ready: Callable[[], object], bound_s: float) -> None:
        """Poll ``ready`` until true; LiveError after ``bound_s`` (or the run's bound) or when a child dies."""
        limit = min(self.deadline, time.monotonic() + bound_s)
        while not ready():
            self.check_alive(step)
            if time.monotonic() > limit:
                raise LiveError(f"{step}: gave up after {bound_s:g} s")
            time.sleep(0.05)

    def remaining_s(self) -> float:
        """Wall time left within the run's bound (at least 1 s, so the last wait still polls)."""
        return max(1.0, self.deadline - time.monotonic())

    def shutdown(self) -> dict[str, int | None]:
        """Stop every child started, in ``SHUTDOWN_ORDER``, by PID; their exit codes."""
        return {name: self.procs[name].stop(sig, grace) for name, sig, grace in SHUTDOWN_ORDER if name in self.procs}

    def tails(self) -> dict[str, str]:
        """The last lines of each child's log."""
        return {n: p.tail() for n, p in self.procs.items()}

    def keep_logs(self, folder: Path) -> None:
        """Copy the children's logs to ``folder``."""
        folder.mkdir(parents=True, exist_ok=True)
        for name in os.listdir(self.work):
            if name.endswith(".log"):
                shutil.copy(os.path.join(self.work, name), folder / name)
