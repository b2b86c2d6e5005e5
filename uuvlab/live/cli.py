"""``uuvlab live-test``: a closed-loop run on a real ROS 1 master (a bag) or ROS 2 graph (a rosbag2).

Exit 0 when the bag was recorded (and, with ``--check``, replays IDENTICAL);
1 when ``--check`` finds a divergence; 2 for a run that could not be made.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from uuvlab.live.vehicle_args import add_fault_options


def _terminate(signum: int, frame: object) -> None:
    # SIGTERM would otherwise end us without stopping the master, recorder and nodes.
    raise KeyboardInterrupt


def _cmd_live_test(args: argparse.Namespace) -> int:
    import signal

    from uuvlab.live.run import live_test
    from uuvlab.live.run2 import live_test_ros2

    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        run = (live_test_ros2 if args.ros == 2 else live_test)(
            args.scenario,
            args.duration,
            Path(args.out),
            seed=args.seed,
            compass_silence=args.compass_silence,
            probe_silence=args.probe_silence,
            command_timeout_s=args.command_timeout,
            timeout_s=args.timeout,
            keep_logs=Path(args.keep_logs) if args.keep_logs else None,
        )
    finally:
        signal.signal(signal.SIGTERM, previous)
    v = run.vehicle
    sent = sum(v["published"].values())
    print(
        f"{run.bag}: {run.scenario} (seed {run.seed}), {run.duration_s:g} s simulated in {v['wall_s']:.1f} s "
        f"of loop ({run.wall_s:.1f} s with start and stop), {sent} messages sent by the vehicle, "
        f"{v['commands_received']} commands ({v['commands_missed']} missed, {v['commands_late']} late), "
        f"thrust zeroed at {v['thrust_zeroed_s'] or 'never'}"
    )
    summary = run.to_dict()
    code = 0
    if args.check:
        from uuvlab.logs import open_log
        from uuvlab.replay import replay

        log = open_log(run.bag)
        linked = replay(log)
        by_log = replay(log, order="log")
        print(
            f"replay (causal links): {linked.verdict}; log-time order: {by_log.verdict}, "
            f"{linked.order_differences} of {len(log.heading)} compass readings placed differently"
        )
        summary["replay"] = {
            "links": linked.verdict,
            "log_order": by_log.verdict,
            "order_differences": linked.order_differences,
            "compass_readings": len(log.heading),
        }
        code = 0 if linked.verdict == "IDENTICAL" else 1
    if args.json:
        from uuvlab.atomic import write_json_atomic

        write_json_atomic(Path(args.json), summary)
    return code


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``live-test`` verb."""
    p = sub.add_parser(
        "live-test",
        help="run a scenario live: ROS 1 master (or ROS 2 graph), recorder, heading node and simulated vehicle",
        description="Start a ROS 1 master on 127.0.0.1 (free port), the recorder "
        "(/usr/lib/rosbag/record), the heading node (uuvlab.onboard.ros1_node) and the "
        "simulated vehicle node (uuvlab.live.ros_vehicle, owning /clock); run SCENARIO for "
        "S simulated seconds; stop them all; leave the bag at OUT. With --ros 2: the same on an "
        "isolated ROS 2 graph (rclpy, uuvlab.onboard.ros2_node, uuvlab.live.ros2_vehicle and "
        "uuvlab.live.ros2_recorder), OUT a rosbag2 folder with MCAP storage.",
    )
    p.add_argument("--ros", type=int, choices=(1, 2), default=1, help="ROS version (default 1)")
    p.add_argument("--scenario", required=True, metavar="NAME", help="scenario name (uuvlab simulate --list)")
    p.add_argument("--duration", required=True, type=float, metavar="S", help="simulated seconds")
    p.add_argument(
        "--out",
        required=True,
        metavar="BAG",
        help="the ROS 1 bag (name.bag) or, with --ros 2, the rosbag2 folder to write; must not exist",
    )
    p.add_argument("--seed", type=int, help="random seed (default: the scenario's)")
    add_fault_options(p)
    p.add_argument("--timeout", type=float, default=300.0, metavar="S", help="wall-time bound of the whole run")
    p.add_argument("--keep-logs", metavar="DIR", help="copy the processes' logs here")
    p.add_argument("--json", metavar="OUT", help="write the run's summary (and --check's verdicts) as JSON")
    p.add_argument(
        "--check",
        action="store_true",
        help="then replay the bag (links, and log-time order) and exit 1 unless IDENTICAL",
    )
    p.set_defaults(handler=_cmd_live_test)
