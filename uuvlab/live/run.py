"""``live_test``: one closed-loop run on a real ROS 1 master, recorded by the real recorder.

Processes, all on 127.0.0.1 and started in their own sessions:

1. ``rosmaster --core -p PORT`` (a free port), ``/use_sim_time`` set true;
2. the simulated vehicle node (``uuvlab.live.ros_vehicle``): it owns ``/clock``
   (latched, sim time 0) and waits;
3. the recorder, ``/usr/lib/rosbag/record`` run directly (the ``rosbag``
   wrapper script would not pass our SIGINT on reliably), so the bag closes;
4. the heading node (``uuvlab.onboard.ros1_node``) with the scenario's
   controller config.

When the recorder is connected to every topic (read from its own XML-RPC
``getBusInfo``) the start parameter is set and the vehicle runs the scenario
on simulated time. Then everything is stopped by PID, in order, whatever
happened: recorder (SIGINT, the bag closes), heading node and vehicle
(SIGINT), master (SIGTERM); SIGKILL only for a process that ignores them.
The whole run is bounded by ``timeout_s`` of wall time.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import xmlrpc.client
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uuvlab.errors import UuvlabError
from uuvlab.onboard import topics

HOST = "127.0.0.1"
RECORDER = "/usr/lib/rosbag/record"
ROSMASTER = "rosmaster"
SYSTEM_PYTHON = os.environ.get("UUVLAB_ROS_PYTHON", "/usr/bin/python3")
GO_PARAM = "/uuvlab_live/go"
CALLER = "/uuvlab_live_test"
REPO_ROOT = str(Path(__file__).resolve().parents[2])

#: What the recorder stores: the vehicle's whole contract plus the applied thrust.
RECORDED_TOPICS: tuple[str, ...] = (
    *topics.SONAR_TOPICS.values(),
    topics.COMPASS_TOPIC,
    topics.TARGET_TOPIC,
    topics.PLAN_TOPIC,
    topics.CONTROL_TOPIC,
    topics.THRUSTER_TOPIC,
    topics.GROUND_TRUTH_TOPIC,
    topics.CONFIG_TOPIC,
    topics.THRUST_APPLIED_TOPIC,
)


class LiveError(UuvlabError):
    """A live run that could not be carried out; names the step and the process that failed."""


@dataclass(frozen=True)
class LiveRun:
    """What a live run left behind."""

    bag: Path
    scenario: str
    seed: int
    duration_s: float
    wall_s: float
    port: int
    vehicle: dict[str, Any]  # the vehicle node's summary (messages published, commands, watchdog)
    exit_codes: dict[str, int | None]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        return {
            "bag": str(self.bag),
            "scenario": self.scenario,
            "seed": self.seed,
            "duration_s": self.duration_s,
            "wall_s": self.wall_s,
            "port": self.port,
            "vehicle": self.vehicle,
            "exit_codes": self.exit_codes,
        }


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


class _Proc:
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
        return self.popen.pid

    def tail(self, lines: int = 3) -> str:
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


def _master(port: int) -> xmlrpc.client.ServerProxy:
    return xmlrpc.client.ServerProxy(f"http://{HOST}:{port}/")


def _call(proxy: Any, method: str, *args: Any) -> Any:
    """One ROS XML-RPC call; None when it fails or answers with an error code."""
    try:
        code, _msg, value = getattr(proxy, method)(CALLER, *args)
    except (OSError, xmlrpc.client.Error):
        return None
    return value if code == 1 else None


def _recorder_connected(port: int, node: str, topics: Sequence[str]) -> list[str]:
    """Topics the recorder has no live inbound connection on yet."""
    uri = _call(_master(port), "lookupNode", node)
    if not uri:
        return list(topics)
    info = _call(xmlrpc.client.ServerProxy(uri), "getBusInfo") or []
    have = {entry[4] for entry in info if len(entry) > 5 and entry[2] == "i" and entry[5]}
    return [t for t in topics if t not in have]


def _discard_partial(out: Path, keep_logs: Path | None) -> None:
    """A failed run's bag is not a result: move it to ``keep_logs`` (if given) or delete it."""
    for p in (out, Path(str(out) + ".active")):
        if p.exists():
            if keep_logs is not None:
                shutil.move(str(p), str(keep_logs / p.name))
            else:
                p.unlink()


def live_test(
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
    """Run ``scenario`` for ``duration_s`` simulated seconds live and leave the bag at ``out``.

    ``compass_silence`` (``"START:END"``) and ``probe_silence``
    (``["PROBES@START:END", ...]``) are the vehicle's faults (simulated
    seconds). ``config`` (a ControllerConfig dict) replaces the scenario's controller
    config for the heading node (tests use it to feed a malformed one).
    Raises ``LiveError`` naming the step that failed; every process started
    is stopped before it returns or raises, and a failed run leaves no bag
    at ``out`` (with ``keep_logs`` it is moved there, beside the logs).
    """
    from uuvlab.logs.errors import OutputExistsError
    from uuvlab.sim.scenarios import get_scenario

    out = Path(out)
    if out.suffix != ".bag":
        raise LiveError(f"{out}: the recorder writes ROS 1 bags; give a name ending in .bag")
    for p in (out, Path(str(out) + ".active")):
        if p.exists() or p.is_symlink():
            raise OutputExistsError(p, "exists already; uuvlab never overwrites (choose another --out)")
    if not out.parent.is_dir():
        raise LiveError(f"{out}: folder {out.parent} does not exist")
    if not (duration_s > 0):
        raise LiveError(f"--duration must be > 0 s, got {duration_s!r}")
    for tool in (RECORDER, SYSTEM_PYTHON):
        if not os.access(tool, os.X_OK):
            raise LiveError(
                f"{tool} is missing: install ros-core python3-rospy python3-rosbag (scripts/system-packages.txt)"
            )
    if shutil.which(ROSMASTER) is None:
        raise LiveError("rosmaster is missing: install ros-core (scripts/system-packages.txt)")
    sc = get_scenario(scenario).with_options(seed=seed, duration_s=duration_s)
    work = tempfile.mkdtemp(prefix="uuvlab-live-")
    cfg_path = os.path.join(work, "controller.json")
    with open(cfg_path, "w", encoding="utf-8") as fh:
        json.dump({"controller": sc.controller_config().to_dict() if config is None else config}, fh)
    summary_path = os.path.join(work, "vehicle-summary.json")
    port = free_port()
    env = ros_env(port, work)
    started = time.monotonic()
    deadline = started + timeout_s
    procs: dict[str, _Proc] = {}
    codes: dict[str, int | None] = {}
    ok = False

    def check_alive(step: str) -> None:
        for name, proc in procs.items():
            code = proc.popen.poll()
            if code is not None:
                raise LiveError(f"{step}: the {name} exited with status {code}: {proc.tail()}")
        if time.monotonic() > deadline:
            raise LiveError(f"{step}: not done within the {timeout_s:g} s wall-time bound")

    def wait_for(step: str, ready: Any, bound_s: float) -> None:
        limit = min(deadline, time.monotonic() + bound_s)
        while not ready():
            check_alive(step)
            if time.monotonic() > limit:
                raise LiveError(f"{step}: gave up after {bound_s:g} s")
            time.sleep(0.05)

    try:
        procs["master"] = _Proc("master", [ROSMASTER, "--core", "-p", str(port)], env, work)
        wait_for("starting the master", lambda: _call(_master(port), "getPid") is not None, 20.0)
        if _call(_master(port), "setParam", "/use_sim_time", True) is None:
            raise LiveError("cannot set /use_sim_time on the master")
        vehicle_argv = [
            SYSTEM_PYTHON,
            "-m",
            "uuvlab.live.ros_vehicle",
            "--scenario",
            sc.name,
            "--seed",
            str(sc.seed),
            "--duration",
            repr(sc.duration_s),
            "--command-timeout",
            repr(command_timeout_s),
            "--subscribers",
            "2",
            "--wait-param",
            GO_PARAM,
            "--summary",
            summary_path,
            "--start-timeout",
            repr(max(1.0, timeout_s)),
        ]
        if compass_silence:
            vehicle_argv += ["--compass-silence", compass_silence]
        for text in probe_silence:
            vehicle_argv += ["--probe-silence", text]
        procs["vehicle node"] = _Proc("vehicle", vehicle_argv, env, work)
        wait_for(
            "starting the vehicle node", lambda: _call(_master(port), "lookupNode", "/uuvlab_vehicle") is not None, 30.0
        )
        procs["recorder"] = _Proc(
            "recorder",
            [RECORDER, "-O", str(out), "--tcpnodelay", "__name:=uuvlab_recorder", *RECORDED_TOPICS],
            env,
            work,
        )
        procs["heading node"] = _Proc(
            "heading", [SYSTEM_PYTHON, "-m", "uuvlab.onboard.ros1_node", "--config", cfg_path], env, work
        )
        wait_for(
            "connecting the recorder to every topic",
            lambda: not _recorder_connected(port, "/uuvlab_recorder", RECORDED_TOPICS),
            30.0,
        )
        if _call(_master(port), "setParam", GO_PARAM, True) is None:
            raise LiveError("cannot set the start parameter on the master")
        wait_for("running the scenario", lambda: os.path.exists(summary_path), max(1.0, deadline - time.monotonic()))
        with open(summary_path, encoding="utf-8") as fh:
            vehicle = json.load(fh)
        time.sleep(1.0)  # the last messages are still on their way to the recorder
        check_alive("after the run")
        ok = True
    finally:
        # In order, by PID, whatever happened above.
        for name, sig, grace in (
            ("recorder", signal.SIGINT, 15.0),
            ("heading node", signal.SIGINT, 5.0),
            ("vehicle node", signal.SIGINT, 5.0),
            ("master", signal.SIGTERM, 5.0),
        ):
            if name in procs:
                codes[name] = procs[name].stop(sig, grace)
        failed_tails = {n: p.tail() for n, p in procs.items()}
        if keep_logs is not None:
            keep_logs.mkdir(parents=True, exist_ok=True)
            for name in os.listdir(work):
                if name.endswith(".log"):
                    shutil.copy(os.path.join(work, name), keep_logs / name)
        shutil.rmtree(work, ignore_errors=True)
        if not ok:
            _discard_partial(out, keep_logs)
    if codes.get("recorder") not in (0, -signal.SIGINT):
        _discard_partial(out, keep_logs)
        raise LiveError(f"the recorder exited with status {codes.get('recorder')}: {failed_tails.get('recorder')}")
    if not out.exists():
        raise LiveError(f"{out}: the recorder left no bag ({failed_tails.get('recorder')})")
    return LiveRun(out, sc.name, sc.seed, sc.duration_s, time.monotonic() - started, port, vehicle, codes)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m uuvlab.live.run SCENARIO DURATION OUT`` (the CLI verb is ``uuvlab live-test``)."""
    args = list(sys.argv[1:] if argv is None else argv)
    run = live_test(args[0], float(args[1]), Path(args[2]))
    print(json.dumps(run.vehicle, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
