"""A real ROS 2 graph for the tests: rclpy from the [ros2] extra, one isolated domain per test.

The uuv_msgs typesupport is built once per session (``uuvlab.onboard.ros2_msgs``, about a
minute the first time on a machine, then cached). Waits are on conditions, each bounded
only by a generous deadline that a loaded machine never reaches in a passing run.
"""

from __future__ import annotations

import platform
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from uuvlab.live.ros2_env import free_domain_id, ros2_env

REPO_ROOT = Path(__file__).resolve().parents[3]
#: A bound on every wait, far above what a passing run takes (the first wait may include discovery).
DEADLINE_S = 120.0


def _rclpy_missing() -> str:
    try:
        import rclpy  # noqa: F401 (the import is the probe)
    except ImportError as err:
        if platform.machine() not in ("x86_64", "aarch64") or sys.platform != "linux":
            return f"rclpy has no wheels for {sys.platform}/{platform.machine()} ({err})"
        return f"rclpy is not importable ({err}): `make setup` installs the [ros2] extra"
    return ""


@pytest.fixture(scope="session")
def uuv_msgs() -> dict[str, Any]:
    """The uuv_msgs classes (built on first use)."""
    missing = _rclpy_missing()
    if missing:
        pytest.skip(missing)
    from uuvlab.onboard.ros2_msgs import message_classes

    return message_classes()


class Graph:
    """One isolated ROS 2 domain: a node of the test's own, and the processes it started."""

    def __init__(self, domain: int, home: Path) -> None:
        import rclpy
        import rclpy.executors

        self.domain = domain
        self.home = home
        self.env = ros2_env(domain, str(home))
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node("uuvlab_test", context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.procs: list[subprocess.Popen[str]] = []

    def start(self, args: list[str]) -> subprocess.Popen[str]:
        """Start ``python -m uuvlab.onboard.ros2_node ARGS`` on this graph."""
        proc = subprocess.Popen(
            [sys.executable, "-m", "uuvlab.onboard.ros2_node", *args],
            env=self.env,
            cwd=REPO_ROOT,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        self.procs.append(proc)
        return proc

    def spin_until(self, done: Callable[[], bool], what: str) -> None:
        """Spin the test's node until ``done()`` holds (bounded by DEADLINE_S)."""
        end = time.monotonic() + DEADLINE_S
        while not done():
            if time.monotonic() > end:
                raise AssertionError(f"timed out waiting for {what}")
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        for proc in self.procs:
            if proc.poll() is None:
                proc.send_signal(2)
        for proc in self.procs:
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            if proc.stdout:
                proc.stdout.close()
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


@pytest.fixture
def graph(uuv_msgs: dict[str, Any], tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Graph]:
    """An isolated ROS 2 graph for one test."""
    domain = free_domain_id()
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
    monkeypatch.setenv("ROS_LOG_DIR", str(tmp_path / "ros-log"))
    g = Graph(domain, tmp_path / "ros-home")
    try:
        yield g
    finally:
        g.close()


def wait_exit(proc: subprocess.Popen[str]) -> tuple[int, str]:
    """Wait for a node that must stop by itself; its exit status and output."""
    out, _ = proc.communicate(timeout=DEADLINE_S)
    return proc.returncode, out
