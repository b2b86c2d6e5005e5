"""Foreign logs for the honest-answers tests (issue 23), written with rosbags' writers (not with uuvlab).

- ``write_tracking_bag``: a Gazebo BlueROV2 bag tracking a helical reference. It
  holds no estimator: the heading is only in the simulator's ground-truth pose;
  an MPC's error (``/bluerov2/mpc/error``, nav_msgs/Odometry, a near-identity
  orientation) is beside it, and must never be taken as the heading.
- ``write_turtlesim_bag``: a ROS 1 bag of ``turtlesim/Pose`` (no header).
- ``write_sonar_only_bag``: a ROS 1 bag of the four contract probe topics and nothing else.
- ``write_empty_bag``: a ROS 1 bag whose topics hold no message.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from tests.logs import gazebo as gz

S = gz.S
WALL0 = gz.WALL0
ERROR = "/bluerov2/mpc/error"
GROUND_TRUTH = "/bluerov2/pose_gt"
REFERENCE = "/bluerov2/mpc/reference"
THRUSTERS = gz.THRUSTERS
TURTLE = "/turtle1/pose"
TURTLE_TYPE = "turtlesim/msg/Pose"
PROBE_TOPICS = ("/sonar/bow_right", "/sonar/stern_right", "/sonar/bow_left", "/sonar/stern_left")


def helix_heading_at(t_s: float) -> float:
    """The tracked reference's compass heading: a helix turning at 6 deg/s from 10 deg (changes every sample)."""
    return (10.0 + 6.0 * t_s) % 360.0


def write_tracking_bag(path: Path, duration_s: float = 12.0) -> Path:
    """The helical tracking bag (ROS 2, MCAP storage) at ``path``: 10 Hz ground truth, error, reference, thrusters.

    The vehicle lags the reference by 1 deg; the thruster inputs are normalised
    commands in [-1, 1], as the Gazebo thruster plugin takes them.
    """
    store = gz.typestore()
    T = store.types
    with Writer(path, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        c = {t: w.add_connection(t, "nav_msgs/msg/Odometry", typestore=store) for t in (ERROR, GROUND_TRUTH, REFERENCE)}
        for t in THRUSTERS:
            c[t] = w.add_connection(t, gz.FLOAT_STAMPED, typestore=store)
        rows: list[tuple[int, str, bytes]] = []
        for k in range(int(duration_s * 10)):
            sim = k * S // 10
            wall = WALL0 + sim + 3_000_000
            ref = helix_heading_at(sim / S)
            rows.append((wall, ERROR, gz._odom(store, sim, 89.0)))  # ENU yaw ~1 deg: an error, not a heading
            rows.append((wall + 1000, GROUND_TRUTH, gz._odom(store, sim, ref - 1.0)))
            rows.append((wall + 2000, REFERENCE, gz._odom(store, sim, ref)))
            for j, t in enumerate(THRUSTERS):
                cmd = T[gz.FLOAT_STAMPED](header=gz._header(store, sim), data=0.1 * (j + 1) * math.sin(k / 10))
                rows.append((wall + 4000 + j, t, store.serialize_cdr(cmd, gz.FLOAT_STAMPED)))
        for lt, topic, data in sorted(rows):
            w.write(c[topic], lt, data)
    return path


def turtle_typestore():
    """ROS 1 Noetic types plus turtlesim/Pose (a message with no header)."""
    store = get_typestore(Stores.ROS1_NOETIC)
    msgdef = "float32 x\nfloat32 y\nfloat32 theta\nfloat32 linear_velocity\nfloat32 angular_velocity\n"
    store.register(get_types_from_msg(msgdef, TURTLE_TYPE))
    return store


def turtle_theta_at(k: int) -> float:
    """The turtle's theta (rad) in message ``k``: a slow turn."""
    return float(np.float32(0.5 + 0.002 * k))


def write_turtlesim_bag(path: Path, count: int = 50) -> Path:
    """A ROS 1 bag of ``/turtle1/pose`` (turtlesim/Pose) at 10 Hz."""
    store = turtle_typestore()
    with Writer1(path) as w:
        conn = w.add_connection(TURTLE, TURTLE_TYPE, typestore=store)
        for k in range(count):
            msg = store.types[TURTLE_TYPE](
                x=np.float32(5.5), y=np.float32(5.5), theta=np.float32(turtle_theta_at(k)),
                linear_velocity=np.float32(1.0), angular_velocity=np.float32(0.1),
            )  # fmt: skip
            w.write(conn, WALL0 + k * S // 10, store.serialize_ros1(msg, TURTLE_TYPE))
    return path


def write_sonar_only_bag(path: Path, count: int = 20) -> Path:
    """A ROS 1 bag of the four contract probe topics (sensor_msgs/Range, 2 m each) and nothing else."""
    store = get_typestore(Stores.ROS1_NOETIC)
    T = store.types
    with Writer1(path) as w:
        conns = [w.add_connection(t, "sensor_msgs/msg/Range", typestore=store) for t in PROBE_TOPICS]
        for k in range(count):
            ns = WALL0 + k * S // 10
            hdr = T["std_msgs/msg/Header"](
                seq=k, stamp=T["builtin_interfaces/msg/Time"](sec=ns // S, nanosec=ns % S), frame_id=""
            )
            for conn in conns:
                msg = T["sensor_msgs/msg/Range"](
                    header=hdr, radiation_type=0, field_of_view=0.1, min_range=0.3, max_range=6.0, range=2.0
                )
                w.write(conn, ns, store.serialize_ros1(msg, "sensor_msgs/msg/Range"))
    return path


def write_empty_bag(path: Path) -> Path:
    """A ROS 1 bag with the compass and a probe topic declared and no message at all."""
    store = get_typestore(Stores.ROS1_NOETIC)
    with Writer1(path) as w:
        w.add_connection("/sonar/bow_right", "sensor_msgs/msg/Range", typestore=store)
        w.add_connection("/imu/data", "sensor_msgs/msg/Imu", typestore=store)
    return path
