"""The guesser on foreign logs: estimators before ground truth, targets, thrusters, no sonar head as heading.

The Gazebo-style bag is written by rosbags (tests/logs/gazebo.py); the expected
values are the ones written there, worked out independently of uuvlab.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.logs import gazebo as gz
from uuvlab.logs import open_log
from uuvlab.logs.guess import HOW, TRUTH_NOTE, guess_map

ODOM = "nav_msgs/msg/Odometry"


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    return gz.write_gazebo_bag(tmp_path_factory.mktemp("gz") / "bluerov2", duration_s=12.0)


def _src(m, signal):
    return m.for_signal(signal)


def test_gazebo_bag_maps_estimator_reference_thrusters_and_ground_truth(bag):
    log = open_log(bag, cache=False)
    m = log.signal_map
    (h,) = _src(m, "heading")
    assert (h.topic, h.field, h.convert) == (gz.ESTIMATE, "pose.pose.orientation", "enu_quat_to_heading")
    assert _src(m, "target")[0].topic == gz.REFERENCE
    assert [s.topic for s in _src(m, "thrusters")] == list(gz.THRUSTERS)
    assert [s.thruster for s in _src(m, "thrusters")] == [1, 2, 3, 4]
    assert _src(m, "ground_truth")[0].topic == gz.GROUND_TRUTH
    # several candidates for the heading: one taken, the guess says so and lists the other
    said = next(g for g in m.guessed if g.startswith("heading:"))
    assert gz.ESTIMATE in said and "other candidates: " + gz.IMU in said
    # the values: compass headings written as ENU quaternions come back as written
    k = 50
    assert log.heading["heading_deg"].iloc[k] == pytest.approx(gz.heading_at(k / 10), abs=1e-9)
    assert log.target["heading_deg"].to_numpy() == pytest.approx([60.0] * len(log.target), abs=1e-9)
    assert log.ground_truth["heading_deg"].iloc[k] == pytest.approx(gz.heading_at(k / 10) + 0.5, abs=1e-9)
    # thrusters: one row per round of the four topics, thruster j's input (j+1) * (60 - heading)
    assert len(log.thrusters) == 120
    row = log.thrusters.iloc[k]
    for j in range(4):
        assert row[f"t{j + 1}_n"] == pytest.approx((j + 1) * (60.0 - gz.heading_at(k / 10)), abs=1e-9)
    # the sim clock was put onto log time: every t_s inside the log
    for df in (log.heading, log.target, log.thrusters, log.ground_truth):
        assert df["t_s"].min() >= 0.0 and df["t_s"].max() <= log.meta.duration_s


def test_a_sonar_head_angle_is_not_the_heading():
    # a real BlueROV2 sonar bag: the Tritech Micron's head angle steps 1.8 deg per ping
    m = guess_map({"/tritech_micron/heading": "std_msgs/msg/Float64", "/imu/data": "sensor_msgs/msg/Imu"})
    assert m.for_signal("heading")[0].topic == "/imu/data"
    only = guess_map({"/tritech_micron/heading": "std_msgs/msg/Float64"})
    assert not only.for_signal("heading")
    (missing,) = [x for x in only.missing if x.startswith("heading")]
    assert HOW in missing and "/tritech_micron/heading" in missing  # names the editor and what could be mapped


def test_ground_truth_is_the_heading_of_last_resort_and_says_so():
    topics = {"/rov/pose_gt": ODOM, "/rov/ground_truth/odom": ODOM, "/rov/groundtruth": ODOM}
    m = guess_map(topics)
    (h,) = m.for_signal("heading")
    assert h.topic in topics and h.convert == "enu_quat_to_heading"
    assert TRUTH_NOTE in next(g for g in m.guessed if g.startswith("heading:"))
    assert m.for_signal("ground_truth")[0].topic in topics


def test_four_odometry_topics_one_is_chosen_and_the_others_listed():
    topics = {"/a/odom": ODOM, "/b/odometry/filtered": ODOM, "/c/pose": ODOM, "/d/state": ODOM}
    m = guess_map(topics)
    (h,) = m.for_signal("heading")
    said = next(g for g in m.guessed if g.startswith("heading:"))
    others = said.split("other candidates: ")[1].split(", ")
    assert sorted([h.topic, *others]) == sorted(topics)
    assert h.topic != "/c/pose"  # a name that says estimator (odom, filtered, state) first


@pytest.mark.parametrize(
    "topic,typ,field",
    [
        ("/pose", "geometry_msgs/msg/PoseStamped", "pose.orientation"),
        ("/amcl_pose", "geometry_msgs/msg/PoseWithCovarianceStamped", "pose.pose.orientation"),
        ("/imu/data", "sensor_msgs/msg/Imu", "orientation"),
    ],
)
def test_orientations_of_poses_and_imus(topic, typ, field):
    (h,) = guess_map({topic: typ}).for_signal("heading")
    assert (h.topic, h.field, h.convert) == (topic, field, "enu_quat_to_heading")


def test_named_floats_targets_ranges_and_thruster_arrays():
    m = guess_map(
        {
            "/nav/compass_deg": "std_msgs/msg/Float64",
            "/control/heading_setpoint": "std_msgs/msg/Float64",
            "/sonar/front_right": "sensor_msgs/msg/LaserScan",
            "/thrusters/cmd": "std_msgs/msg/Float32MultiArray",
        }
    )
    assert m.for_signal("heading")[0].topic == "/nav/compass_deg"
    assert m.for_signal("target")[0].topic == "/control/heading_setpoint"
    (r,) = m.for_signal("ranges")
    assert (r.probe, r.field, r.min_field) == ("bow_right", "ranges[0]", "range_min")
    (t,) = m.for_signal("thrusters")
    assert (t.topic, t.field, t.thruster) == ("/thrusters/cmd", "data", 0)


def test_a_sweeping_angle_taken_as_heading_is_flagged(tmp_path, bag):
    # a sonar head's angle under a name that says nothing of sonar: 1.8 deg per ping, across north
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    path = tmp_path / "sweep"
    with Writer(path, version=8, storage_plugin=StoragePlugin.SQLITE3) as w:
        c = w.add_connection("/head/yaw_deg", "std_msgs/msg/Float64", typestore=store)
        for k in range(60):
            msg = store.types["std_msgs/msg/Float64"](data=(300.0 + 1.8 * k) % 360.0)
            w.write(c, gz.WALL0 + k * gz.S // 10, store.serialize_cdr(msg, "std_msgs/msg/Float64"))
    log = open_log(path, cache=False)
    assert log.signal_map.for_signal("heading")[0].topic == "/head/yaw_deg"
    (issue,) = [i for i in log.issues if i.code == "heading-suspect"]
    assert issue.topic == "/head/yaw_deg" and "+1.80 deg per message" in issue.message
    # a vehicle's heading (the estimator of the Gazebo bag, a simulated compass) is not flagged
    assert not [i for i in open_log(bag, cache=False).issues if i.code == "heading-suspect"]
    case1 = open_log(Path(__file__).resolve().parents[2] / "datasets" / "paper" / "case-1.bag", cache=False)
    assert not [i for i in case1.issues if i.code == "heading-suspect"]
