"""Gazebo-style BlueROV2 bags for the foreign-log tests, written with rosbags (not with uuvlab).

What a uuv_simulator / Gazebo BlueROV2 recording holds: an estimator's
nav_msgs/Odometry, the simulator's ``*_gt`` ground truth (Odometry too), an MPC
reference (Odometry), per-thruster ``uuv_gazebo_ros_plugins_msgs/FloatStamped``
inputs, an IMU, and (on sonar-equipped vehicles) a scanning sonar head's angle
as a bare Float64 that steps 1.8 deg per ping. Header stamps are simulated time
from 0; log times are the recorder's wall clock.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

S = 1_000_000_000
WALL0 = 1_688_042_870 * S
FLOAT_STAMPED = "uuv_gazebo_ros_plugins_msgs/msg/FloatStamped"
ESTIMATE = "/bluerov2/odometry/filtered"
GROUND_TRUTH = "/bluerov2/pose_gt"
REFERENCE = "/bluerov2/mpc/reference"
IMU = "/bluerov2/imu"
SONAR_HEAD = "/tritech_micron/heading"
THRUSTERS = tuple(f"/bluerov2/thrusters/{k}/input" for k in range(4))


def typestore():
    """ROS 2 Humble types plus the Gazebo plugin's FloatStamped."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg("std_msgs/Header header\nfloat64 data\n", FLOAT_STAMPED))
    return store


def heading_at(t_s: float) -> float:
    """The vehicle's compass heading: 40 deg settling exponentially onto the 60 deg reference."""
    return 60.0 - 20.0 * math.exp(-t_s / 3.0)


def write_gazebo_bag(path: Path, duration_s: float = 20.0, *, sonar: bool = True) -> Path:
    """A Gazebo-style BlueROV2 bag (ROS 2, MCAP storage) at ``path``; 10 Hz estimator, 5 Hz reference."""
    store = typestore()
    T = store.types
    with Writer(path, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        c = {t: w.add_connection(t, "nav_msgs/msg/Odometry", typestore=store) for t in (ESTIMATE, GROUND_TRUTH)}
        c[REFERENCE] = w.add_connection(REFERENCE, "nav_msgs/msg/Odometry", typestore=store)
        c[IMU] = w.add_connection(IMU, "sensor_msgs/msg/Imu", typestore=store)
        for t in THRUSTERS:
            c[t] = w.add_connection(t, FLOAT_STAMPED, typestore=store)
        if sonar:
            c[SONAR_HEAD] = w.add_connection(SONAR_HEAD, "std_msgs/msg/Float64", typestore=store)
        rows: list[tuple[int, str, bytes]] = []
        for k in range(int(duration_s * 10)):
            sim = k * S // 10  # simulated time from 0
            wall = WALL0 + sim + 3_000_000  # recorded 3 ms later, on the wall clock
            hdg = heading_at(sim / S)
            rows.append((wall, ESTIMATE, _odom(store, sim, hdg)))
            rows.append((wall + 1000, GROUND_TRUTH, _odom(store, sim, hdg + 0.5)))
            rows.append((wall + 2000, IMU, _imu(store, sim, hdg)))
            if k % 2 == 0:
                rows.append((wall + 3000, REFERENCE, _odom(store, sim, 60.0)))
            for j, t in enumerate(THRUSTERS):
                msg = T[FLOAT_STAMPED](header=_header(store, sim), data=float(j + 1) * (60.0 - hdg))
                rows.append((wall + 4000 + j, t, store.serialize_cdr(msg, FLOAT_STAMPED)))
            if sonar:
                angle = (k * 1.8) % 360.0  # the head steps 1.8 deg per ping
                rows.append(
                    (
                        wall + 5000,
                        SONAR_HEAD,
                        store.serialize_cdr(T["std_msgs/msg/Float64"](data=angle), "std_msgs/msg/Float64"),
                    )
                )
        for lt, topic, data in sorted(rows):
            w.write(c[topic], lt, data)
    return path


def _header(store, ns: int):
    T = store.types
    return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=ns // S, nanosec=ns % S), frame_id="")


def _quat(store, compass_deg: float):
    yaw = math.radians(90.0 - compass_deg)  # compass (0 = north, clockwise) -> ENU yaw (0 = east, CCW)
    return store.types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def _odom(store, ns: int, compass_deg: float) -> bytes:
    T = store.types
    pose = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0), orientation=_quat(store, compass_deg)
    )
    v3 = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    msg = T["nav_msgs/msg/Odometry"](
        header=_header(store, ns),
        child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](linear=v3, angular=v3), covariance=np.zeros(36)
        ),
    )
    return store.serialize_cdr(msg, "nav_msgs/msg/Odometry")


def _imu(store, ns: int, compass_deg: float) -> bytes:
    T = store.types
    v3 = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    cov = np.zeros(9)
    msg = T["sensor_msgs/msg/Imu"](
        header=_header(store, ns),
        orientation=_quat(store, compass_deg),
        orientation_covariance=cov,
        angular_velocity=v3,
        angular_velocity_covariance=cov,
        linear_acceleration=v3,
        linear_acceleration_covariance=cov,
    )
    return store.serialize_cdr(msg, "sensor_msgs/msg/Imu")


def write_imu_only(path: Path, compass_deg: float, seconds: float) -> Path:
    """A ROS 2 bag holding nothing but an IMU at 10 Hz, stamps on the log clock."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    T = store.types
    yaw = math.radians(90.0 - compass_deg)
    with Writer(path, version=8, storage_plugin=StoragePlugin.SQLITE3) as w:
        c = w.add_connection("/imu/data", "sensor_msgs/msg/Imu", typestore=store)
        for k in range(int(seconds * 10)):
            ns = WALL0 + k * S // 10
            hdr = T["std_msgs/msg/Header"](
                stamp=T["builtin_interfaces/msg/Time"](sec=ns // S, nanosec=ns % S), frame_id=""
            )
            v3 = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
            q = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))
            cov = np.zeros(9)
            msg = T["sensor_msgs/msg/Imu"](
                header=hdr,
                orientation=q,
                orientation_covariance=cov,
                angular_velocity=v3,
                angular_velocity_covariance=cov,
                linear_acceleration=v3,
                linear_acceleration_covariance=cov,
            )
            w.write(c, ns, store.serialize_cdr(msg, "sensor_msgs/msg/Imu"))
    return path
