"""``live_test_ros2``: one closed-loop run on a real ROS 2 graph, recorded to a rosbag2 (MCAP).

The ROS 2 twin of ``uuvlab.live.run``. Processes, each in its own session, on
an isolated graph (``uuvlab.live.ros2_env``: a free ``ROS_DOMAIN_ID``, discovery
on 127.0.0.1 only), all on the venv's Python with the ``[ros2]`` extra:

1. the simulated vehicle (``uuvlab.live.ros2_vehicle``): owns ``/clock``
   (transient_local, sim time 0) and waits;
2. the recorder (``uuvlab.live.ros2_recorder``): rosbag2 with MCAP storage;
3. the heading node (``uuvlab.onboard.ros2_node``) with the scenario's
   controller config and ``use_sim_time``.

When the recorder has a publisher on every topic (its status file) the go
file is created and the vehicle runs the scenario in lockstep. Once the
recorder has received every message the vehicle sent and received (its own
counts), everything is stopped by PID in order (recorder SIGINT: the bag
closes; heading node, vehicle), whatever happened; the run is bounded by
``timeout_s`` of wall time. The uuv_msgs typesupport is built first
(``uuvlab.onboard.ros2_msgs``), so the nodes start on a built cache.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .ros2_env import free_domain_id, ros2_env
from .run import RECORDED_TOPICS, LiveRun, expected_counts
from .session import REPO_ROOT, LiveError, Session

if TYPE_CHECKING:
    from uuvlab.sim.scenarios import Scenario


def _check_request(out: Path, duration_s: float) -> None:
    """Refuse, before anything starts, a run that cannot succeed (output there, no rclpy)."""
    from uuvlab.logs.errors import OutputExistsError

    if out.exists() or out.is_symlink():
        raise OutputExistsError(out, "exists already; uuvlab never overwrites (choose another --out)")
    if not out.parent.is_dir():
        raise LiveError(f"{out}: folder {out.parent} does not exist")
    if not (duration_s > 0):
        raise LiveError(f"--duration must be > 0 s, got {duration_s!r}")
    try:
        import rclpy  # noqa: F401 (the import is the check)
    except ImportError as err:
        raise LiveError(f"rclpy is not importable ({err}): install uuvlab[ros2] (make setup)") from err


def _vehicle_argv(
    sc: Scenario,
    summary_path: str,
    go_path: str,
    command_timeout_s: float,
    timeout_s: float,
    compass_silence: str | None,
    probe_silence: Sequence[str],
) -> list[str]:
    """The vehicle node's command line: two subscribers per sensor topic, start on the go file."""
    argv = [sys.executable, "-m", "uuvlab.live.ros2_vehicle", "--scenario", sc.name, "--seed", str(sc.seed)]
    argv += ["--duration", repr(sc.duration_s), "--command-timeout", repr(command_timeout_s)]
    argv += ["--subscribers", "2", "--go-file", go_path, "--summary", summary_path]
    argv += ["--start-timeout", repr(max(1.0, timeout_s))]
    if compass_silence:
        argv += ["--compass-silence", compass_silence]
    for text in probe_silence:
        argv += ["--probe-silence", text]
    return argv


def _status(path: str) -> dict[str, Any]:
    try:
        with open(path, encoding="utf-8") as fh:
            out: dict[str, Any] = json.load(fh)
            return out
    except (OSError, ValueError):
        return {}


def _record(session: Session, status_path: str, summary_path: str, go_path: str) -> dict[str, Any]:
    """Once the recorder hears every topic, start the vehicle; its summary when the recorder has it all."""

    def all_matched() -> bool:
        matched = _status(status_path).get("matched", {})
        return all(matched.get(t, 0) >= 1 for t in RECORDED_TOPICS)

    session.wait_for("connecting the recorder to every topic", all_matched, session.remaining_s())
    Path(go_path).touch()
    session.wait_for("running the scenario", lambda: os.path.exists(summary_path), session.remaining_s())
    with open(summary_path, encoding="utf-8") as fh:
        vehicle: dict[str, Any] = json.load(fh)
    sent = expected_counts(vehicle)
    short: dict[str, tuple[int, int]] = {}

    def recorded_all() -> bool:
        have = _status(status_path).get("counts", {})
        short.clear()
        short.update({t: (int(have.get(t, 0)), n) for t, n in sent.items() if int(have.get(t, 0)) < n})
        return not short

    try:
        session.wait_for("the recorder receiving every message", recorded_all, session.remaining_s())
    except LiveError as err:
        raise LiveError(f"{err} (received / sent: {short})") from err
    session.check_alive("after the run")
    return vehicle


def _session(domain: int, work: str, timeout_s: float) -> Session:
    """A live session whose children run on the isolated graph ``domain`` with this checkout importable."""
    session = Session(0, work, timeout_s)
    session.env = ros2_env(domain, work)
    path = session.env.get("PYTHONPATH")
    session.env["PYTHONPATH"] = REPO_ROOT + (os.pathsep + path if path else "")
    return session


def live_test_ros2(
    scenario: str,
    duration_s: float,
    out: Path,
    *,
    seed: int | None = None,
    compass_silence: str | None = None,
    probe_silence: Sequence[str] = (),
    command_timeout_s: float = 0.5,
    config: dict[str, Any] | None = None,
    timeout_s: float = 300.0,
    keep_logs: Path | None = None,
) -> LiveRun:
    """Run ``scenario`` live on ROS 2 for ``duration_s`` simulated seconds; the rosbag2 folder at ``out``.

    The options are ``uuvlab.live.run.live_test``'s. ``LiveRun.port`` holds the
    ROS_DOMAIN_ID the run used. A failed run leaves nothing at ``out`` (with
    ``keep_logs``, the partial bag is moved there beside the logs).
    """
    from uuvlab.onboard.ros2_msgs import ensure_built
    from uuvlab.sim.scenarios import get_scenario

    out = Path(out)
    _check_request(out, duration_s)
    sc = get_scenario(scenario).with_options(seed=seed, duration_s=duration_s)
    ensure_built()  # once, here, rather than three nodes waiting on the build lock
    work = tempfile.mkdtemp(prefix="uuvlab-live2-")  # not the ROS 1 runs' marker (tests/live/conftest.py)
    cfg_path = os.path.join(work, "controller.json")
    with open(cfg_path, "w", encoding="utf-8") as fh:
        json.dump({"controller": sc.controller_config().to_dict() if config is None else config}, fh)
    summary_path = os.path.join(work, "vehicle-summary.json")
    status_path = os.path.join(work, "recorder-status.json")
    go_path = os.path.join(work, "go")
    domain = free_domain_id()
    session = _session(domain, work, timeout_s)
    ok = False
    try:
        argv = _vehicle_argv(sc, summary_path, go_path, command_timeout_s, timeout_s, compass_silence, probe_silence)
        session.start("vehicle node", "vehicle", argv)
        session.start(
            "recorder",
            "recorder",
            [sys.executable, "-m", "uuvlab.live.ros2_recorder", "--out", str(out), "--status", status_path],
        )
        heading = [sys.executable, "-m", "uuvlab.onboard.ros2_node", "--config", cfg_path]
        session.start("heading node", "heading", [*heading, "--ros-args", "-p", "use_sim_time:=true"])
        vehicle = _record(session, status_path, summary_path, go_path)
        ok = True
    finally:
        codes = session.shutdown()
        tails = session.tails()
        if keep_logs is not None:
            session.keep_logs(keep_logs)
        shutil.rmtree(work, ignore_errors=True)
        if not ok:
            _discard(out, keep_logs)
    _collect(codes, tails, out, keep_logs)
    wall_s = time.monotonic() - session.started
    return LiveRun(out, sc.name, sc.seed, sc.duration_s, wall_s, domain, vehicle, codes)


def _collect(codes: dict[str, int | None], tails: dict[str, str], out: Path, keep_logs: Path | None) -> None:
    """A bag counts only if the recorder closed it cleanly (its metadata.yaml written); else the run fails."""
    if codes.get("recorder") not in (0, -signal.SIGINT):
        _discard(out, keep_logs)
        raise LiveError(f"the recorder exited with status {codes.get('recorder')}: {tails.get('recorder')}")
    if not (out / "metadata.yaml").exists():
        raise LiveError(f"{out}: the recorder left no bag ({tails.get('recorder')})")


def _discard(out: Path, keep_logs: Path | None) -> None:
    """A failed run's bag folder is not a result: move it to ``keep_logs`` (if given) or delete it."""
    if out.exists():
        if keep_logs is not None:
            shutil.move(str(out), str(keep_logs / out.name))
        else:
            shutil.rmtree(out, ignore_errors=True)
