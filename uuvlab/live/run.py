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
The whole run is bounded by ``timeout_s`` of wall time. Starting, watching
and stopping the processes is ``uuvlab.live.session``; this module is the
order of the steps.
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
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uuvlab.onboard import topics

from .session import LiveError, Session, free_port, recorder_counts, recorder_missing

if TYPE_CHECKING:
    from uuvlab.sim.scenarios import Scenario

RECORDER = "/usr/lib/rosbag/record"
ROSMASTER = "rosmaster"
SYSTEM_PYTHON = os.environ.get("UUVLAB_ROS_PYTHON", "/usr/bin/python3")
GO_PARAM = "/uuvlab_live/go"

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


def _discard_partial(out: Path, keep_logs: Path | None) -> None:
    """A failed run's bag is not a result: move it to ``keep_logs`` (if given) or delete it."""
    for p in (out, Path(str(out) + ".active")):
        if p.exists():
            if keep_logs is not None:
                shutil.move(str(p), str(keep_logs / p.name))
            else:
                p.unlink()


def _check_request(out: Path, duration_s: float) -> None:
    """Refuse, before anything starts, a run that cannot succeed (bad output, no ROS tools)."""
    from uuvlab.logs.errors import OutputExistsError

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


def _vehicle_argv(
    sc: Scenario,
    summary_path: str,
    command_timeout_s: float,
    timeout_s: float,
    compass_silence: str | None,
    probe_silence: Sequence[str],
) -> list[str]:
    """The vehicle node's command line (``uuvlab.live.vehicle_args``): two subscribers, start on GO_PARAM."""
    argv = [SYSTEM_PYTHON, "-m", "uuvlab.live.ros_vehicle", "--scenario", sc.name, "--seed", str(sc.seed)]
    argv += ["--duration", repr(sc.duration_s), "--command-timeout", repr(command_timeout_s)]
    argv += ["--subscribers", "2", "--wait-param", GO_PARAM, "--summary", summary_path]
    argv += ["--start-timeout", repr(max(1.0, timeout_s))]
    if compass_silence:
        argv += ["--compass-silence", compass_silence]
    for text in probe_silence:
        argv += ["--probe-silence", text]
    return argv


def _start_master(session: Session) -> None:
    """The master on its free port, with simulated time on."""
    session.start("master", "master", [ROSMASTER, "--core", "-p", str(session.port)])
    session.wait_for("starting the master", lambda: session.master_call("getPid") is not None, 20.0)
    session.set_param("/use_sim_time", True, "/use_sim_time")


def _start_nodes(session: Session, vehicle_argv: Sequence[str], out: Path, cfg_path: str) -> None:
    """The vehicle node (it latches /clock at 0 and waits), then the recorder and the heading node."""
    session.start("vehicle node", "vehicle", vehicle_argv)
    session.wait_for(
        "starting the vehicle node", lambda: session.master_call("lookupNode", "/uuvlab_vehicle") is not None, 30.0
    )
    recorder = [RECORDER, "-O", str(out), "--tcpnodelay", "__name:=uuvlab_recorder", *RECORDED_TOPICS]
    session.start("recorder", "recorder", recorder)
    session.start("heading node", "heading", [SYSTEM_PYTHON, "-m", "uuvlab.onboard.ros1_node", "--config", cfg_path])


def _record(session: Session, summary_path: str) -> dict[str, Any]:
    """Once the recorder hears every topic, start the vehicle; its summary when the scenario has run."""
    session.wait_for(
        "connecting the recorder to every topic",
        lambda: not recorder_missing(session.port, "/uuvlab_recorder", RECORDED_TOPICS),
        30.0,
    )
    session.set_param(GO_PARAM, True, "the start parameter")
    session.wait_for("running the scenario", lambda: os.path.exists(summary_path), session.remaining_s())
    with open(summary_path, encoding="utf-8") as fh:
        vehicle: dict[str, Any] = json.load(fh)
    # The last messages may still be on their way to the recorder: stop it only once it has
    # received every one of them (by its own count), however long a loaded machine takes.
    sent = expected_counts(vehicle)
    short: dict[str, tuple[int, int]] = {}

    def recorded_all() -> bool:
        have = recorder_counts(session.port, "/uuvlab_recorder")
        short.clear()
        short.update({t: (have.get(t, 0), n) for t, n in sent.items() if have.get(t, 0) < n})
        return not short

    try:
        session.wait_for("the recorder receiving every message", recorded_all, session.remaining_s())
    except LiveError as err:
        raise LiveError(f"{err} (received / sent: {short})") from err
    session.check_alive("after the run")
    return vehicle


def expected_counts(vehicle: dict[str, Any]) -> dict[str, int]:
    """What the recorder must have received once the scenario has run: every message the
    vehicle published, and the heading node's outputs that the vehicle received (its plans,
    one control and one command per command received) and its config."""
    sent = {t: int(n) for t, n in vehicle["published"].items() if t in RECORDED_TOPICS}
    sent[topics.PLAN_TOPIC] = int(vehicle["plans_received"])
    sent[topics.CONTROL_TOPIC] = sent[topics.THRUSTER_TOPIC] = int(vehicle["commands_received"])
    sent[topics.CONFIG_TOPIC] = 1
    return sent


def _collect(codes: dict[str, int | None], tails: dict[str, str], out: Path, keep_logs: Path | None) -> None:
    """A bag counts only if the recorder closed it cleanly; otherwise it is discarded and the run fails."""
    if codes.get("recorder") not in (0, -signal.SIGINT):
        _discard_partial(out, keep_logs)
        raise LiveError(f"the recorder exited with status {codes.get('recorder')}: {tails.get('recorder')}")
    if not out.exists():
        raise LiveError(f"{out}: the recorder left no bag ({tails.get('recorder')})")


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
    from uuvlab.sim.scenarios import get_scenario

    out = Path(out)
    _check_request(out, duration_s)
    sc = get_scenario(scenario).with_options(seed=seed, duration_s=duration_s)
    work = tempfile.mkdtemp(prefix="uuvlab-live-")
    cfg_path = os.path.join(work, "controller.json")
    with open(cfg_path, "w", encoding="utf-8") as fh:
        json.dump({"controller": sc.controller_config().to_dict() if config is None else config}, fh)
    summary_path = os.path.join(work, "vehicle-summary.json")
    session = Session(free_port(), work, timeout_s)
    ok = False
    try:
        _start_master(session)
        argv = _vehicle_argv(sc, summary_path, command_timeout_s, timeout_s, compass_silence, probe_silence)
        _start_nodes(session, argv, out, cfg_path)
        vehicle = _record(session, summary_path)
        ok = True
    finally:
        # In order, by PID, whatever happened above.
        codes = session.shutdown()
        tails = session.tails()
        if keep_logs is not None:
            session.keep_logs(keep_logs)
        shutil.rmtree(work, ignore_errors=True)
        if not ok:
            _discard_partial(out, keep_logs)
    _collect(codes, tails, out, keep_logs)
    wall_s = time.monotonic() - session.started
    return LiveRun(out, sc.name, sc.seed, sc.duration_s, wall_s, session.port, vehicle, codes)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m uuvlab.live.run SCENARIO DURATION OUT`` (the CLI verb is ``uuvlab live-test``)."""
    args = list(sys.argv[1:] if argv is None else argv)
    run = live_test(args[0], float(args[1]), Path(args[2]))
    print(json.dumps(run.vehicle, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
