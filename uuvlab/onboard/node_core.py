"""What the ROS 1 and ROS 2 heading nodes share: the config, and the controller behind one lock.

Both adapters (``ros1_node``, ``ros2_node``) only turn messages into
controller calls and outputs into messages; the order of events, the lock
and the config handling are here, once, so the two nodes cannot drift apart.
Standard library only.
"""

from __future__ import annotations

import json
import sys
import threading
from typing import Any, Callable, Optional

from uuvlab.onboard import ConfigError, ControllerConfig, HeadingController, UuvlabError, __version__
from uuvlab.onboard.messages import HeadingPlan, ThrusterCommand, YawControl

NODE_NAME = "uuvlab_heading"
NS_PER_S = 1_000_000_000


class NodeConfigError(UuvlabError):
    """The node's configuration cannot be used (file unreadable, not JSON/TOML, bad keys)."""

    def __init__(self, source: str, problem: str) -> None:
        self.source = source
        self.problem = problem
        super().__init__(f"config {source}: {problem}")


def config_from_data(data: Any, source: str) -> ControllerConfig:
    """A ControllerConfig from parsed settings, bare or under a ``"controller"`` key."""
    if isinstance(data, dict) and "controller" in data:
        data = data["controller"]
    try:
        return ControllerConfig.from_dict(data)
    except ConfigError as err:
        raise NodeConfigError(source, str(err)) from err


def config_from_text(text: str, source: str) -> ControllerConfig:
    """A ControllerConfig from a JSON text (a ROS parameter holding the settings)."""
    try:
        data = json.loads(text)
    except ValueError as err:
        raise NodeConfigError(source, f"not valid JSON ({err})") from err
    return config_from_data(data, source)


def load_config(path: str) -> ControllerConfig:
    """Read a controller config file (``.toml`` as TOML, anything else as JSON)."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read()
    except OSError as err:
        raise NodeConfigError(path, f"cannot read it ({err.strerror or err})") from err
    if path.endswith(".toml"):
        try:
            import tomllib  # novermin (guarded: JSON works on the vehicle's Python 3.8)
        except ImportError as err:  # Python < 3.11 on an old vehicle computer
            raise NodeConfigError(path, "TOML needs Python >= 3.11; use a JSON file") from err
        try:
            data = tomllib.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
            raise NodeConfigError(path, f"not valid TOML ({err})") from err
    else:
        try:
            data = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as err:
            raise NodeConfigError(path, f"not valid JSON ({err})") from err
    return config_from_data(data, path)


def config_payload(config: ControllerConfig) -> str:
    """The JSON the node publishes once on ``/uuvlab/config``: software version and controller config."""
    return json.dumps(
        {"software_version": __version__, "controller": config.to_dict(), "node": NODE_NAME}, sort_keys=True
    )


def fail(prog: str, problem: str) -> int:
    """Print the one line a node stops with, and return its exit status (2)."""
    print(f"{prog}: error: {problem}", file=sys.stderr)
    return 2


class LockedController:
    """One ``HeadingController`` behind one lock, publishing its outputs under that lock.

    The callbacks of different topics may run on different threads (rospy) or
    executors (rclpy): the lock makes each message one event, consumed whole in
    the order the node takes them, and publishing under it makes outputs leave
    in the order they were made.
    """

    def __init__(
        self,
        config: ControllerConfig,
        publish_plan: Callable[[HeadingPlan], None],
        publish_command: Callable[[YawControl, ThrusterCommand], None],
    ) -> None:
        self.config = config
        self._ctl = HeadingController(config)
        self._lock = threading.Lock()
        self._publish_plan = publish_plan
        self._publish_command = publish_command
        self.consumed = 0

    def on_target(self, stamp_ns: int, heading_deg: float) -> None:
        """A target heading from the operator."""
        with self._lock:
            self.consumed += 1
            self._ctl.on_target(stamp_ns, heading_deg)

    def on_range(self, stamp_ns: int, probe: str, range_m: float, min_range_m: float, max_range_m: float) -> None:
        """One probe reading; publishes the plan when it completes a sonar frame."""
        with self._lock:
            self.consumed += 1
            plan: Optional[HeadingPlan] = self._ctl.on_range(stamp_ns, probe, range_m, min_range_m, max_range_m)
            if plan is not None:
                self._publish_plan(plan)

    def on_heading(self, stamp_ns: int, heading_deg: float) -> None:
        """A compass reading; publishes its control and thrust command (none for a non-finite heading)."""
        with self._lock:
            self.consumed += 1
            result = self._ctl.on_heading(stamp_ns, heading_deg)
            if result is None:
                return  # nothing new to command, and nothing stale repeated
            control, cmd = result
            self._publish_command(control, cmd)
