"""Topic maps: TOML in and out, the guesser on a foreign log, converters against hand-worked values.

The foreign log is written with rosbags' own rosbag2 writer (not uuvlab's):
an IMU, a heading in radians as a bare Float64, per-probe Range topics with
other names, and all four probes in one Float32MultiArray.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from uuvlab.logs import default_map, open_log, parse_map
from uuvlab.logs.errors import TopicMapError
from uuvlab.logs.guess import guess_map
from uuvlab.logs.topicmap import load_map

S = 1_000_000_000
T0 = 1_600_000_000 * S
RANGE_TOPICS = {
    "bow_right": "/sonar_front_right",
    "stern_right": "/sonar_rear_right",
    "bow_left": "/sonar_front_left",
    "stern_left": "/sonar_rear_left",
}


@pytest.fixture(scope="module")
def foreign(tmp_path_factory):
    store = get_typestore(Stores.ROS2_HUMBLE)
    T = store.types
    path = tmp_path_factory.mktemp("foreign") / "bag"
    with Writer(path, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        imu = w.add_connection("/imu/data", "sensor_msgs/msg/Imu", typestore=store)
        yaw = w.add_connection("/heading_rad", "std_msgs/msg/Float64", typestore=store)
        arr = w.add_connection("/sonars", "std_msgs/msg/Float32MultiArray", typestore=store)
        rng = {p: w.add_connection(t, "sensor_msgs/msg/Range", typestore=store) for p, t in RANGE_TOPICS.items()}
        for i in range(5):
            t = T0 + i * S // 10
            stamp = T["builtin_interfaces/msg/Time"](sec=t // S, nanosec=t % S)
            hdr = T["std_msgs/msg/Header"](stamp=stamp, frame_id="base")
            enu_yaw = math.radians(30.0 + i)  # ENU: 0 = east, counter-clockwise
            q = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(enu_yaw / 2), w=math.cos(enu_yaw / 2))
            v3 = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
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
            w.write(imu, t, store.serialize_cdr(msg, "sensor_msgs/msg/Imu"))
            w.write(
                yaw, t + 1000, store.serialize_cdr(T["std_msgs/msg/Float64"](data=-math.pi / 2), "std_msgs/msg/Float64")
            )
            layout = T["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
            data = np.array([1.0, 2.0, 3.0, 4.0 + i], dtype=np.float32)
            w.write(
                arr,
                t + 2000,
                store.serialize_cdr(
                    T["std_msgs/msg/Float32MultiArray"](layout=layout, data=data), "std_msgs/msg/Float32MultiArray"
                ),
            )
            for k, (_p, c) in enumerate(rng.items()):
                r = T["sensor_msgs/msg/Range"](
                    header=hdr, radiation_type=0, field_of_view=0.1, min_range=0.25, max_range=8.0, range=1.5 + k
                )
                w.write(c, t + 3000 + k, store.serialize_cdr(r, "sensor_msgs/msg/Range"))
    return path


def test_guesser_finds_a_named_heading_and_renamed_probes(foreign):
    log = open_log(foreign, cache=False)
    m = log.signal_map
    src = {s.signal + (":" + s.probe if s.probe else ""): s for s in m.sources}
    # a Float64 named like a heading beats an IMU; "rad" in its name means radians
    assert src["heading"].topic == "/heading_rad" and src["heading"].convert == "rad_to_deg"
    assert src["heading"].stamp == "log_time"
    for p, t in RANGE_TOPICS.items():
        assert src[f"ranges:{p}"].topic == t
    assert any("/heading_rad" in g for g in m.guessed)
    assert any(x.startswith("plan") for x in m.missing)
    assert log.heading["heading_deg"].tolist() == [270.0] * 5  # -pi/2 rad
    br = log.ranges[log.ranges["probe"] == "bow_left"]
    assert br["range_m"].tolist() == [3.5] * 5 and br["min_range_m"].tolist() == [0.25] * 5
    assert log.ranges["stamp_ns"].iloc[0] == T0


def test_imu_quaternion_becomes_a_compass_heading(foreign):
    m = parse_map('[heading]\ntopic = "/imu/data"\nfield = "orientation"\nconvert = "enu_quat_to_heading"\n')
    log = open_log(foreign, m, cache=False)
    # ENU yaw 30 + i deg -> compass 90 - (30 + i) = 60 - i deg
    assert log.heading["heading_deg"].to_numpy() == pytest.approx([60.0, 59.0, 58.0, 57.0, 56.0], abs=1e-9)
    assert log.heading["stamp_ns"].tolist() == [T0 + i * S // 10 for i in range(5)]
    assert guess_map({"/imu/data": "sensor_msgs/msg/Imu"}).for_signal("heading")[0].convert == "enu_quat_to_heading"


MAP = """
[heading]
topic = "/heading_rad"
field = "data"
convert = "rad_to_deg"
stamp = "log_time"

[[ranges]]
topic = "/sonars"
field = "data"
probes = ["bow_right", "stern_right", "bow_left", "stern_left"]
min_range_m = 0.2
max_range_m = 10.0
stamp = "log_time"
"""


def test_toml_map_reads_rad_float64_and_an_all_probe_array(foreign, tmp_path):
    f = tmp_path / "map.toml"
    f.write_text(MAP)
    log = open_log(foreign, f, cache=False)
    # -pi/2 rad -> -90 deg -> wrapped to 270
    assert log.heading["heading_deg"].tolist() == [270.0] * 5
    assert log.heading["stamp_ns"].tolist() == [T0 + i * S // 10 + 1000 for i in range(5)]
    assert len(log.ranges) == 20
    first = log.ranges.iloc[:4]
    assert first["probe"].tolist() == ["bow_right", "stern_right", "bow_left", "stern_left"]
    assert first["range_m"].tolist() == [1.0, 2.0, 3.0, 4.0]
    assert log.ranges["range_m"].iloc[-1] == 8.0 and log.ranges["max_range_m"].unique().tolist() == [10.0]
    # one message -> four rows with the same seq
    assert first["seq"].nunique() == 1
    assert log.signal_map.missing == ()  # a given map is used as is: only its own topics can be missing
    log2 = open_log(foreign, parse_map(MAP + '\n[plan]\ntopic = "/nope"\n'), cache=False)
    assert log2.signal_map.missing == ("plan: /nope not in the log",)
    assert any(i.code == "signal-missing" and "/nope" in i.message for i in log2.issues)


def test_map_round_trips_through_toml():
    for m in (default_map(), parse_map(MAP)):
        assert parse_map(m.to_toml()).sources == m.sources


@pytest.mark.parametrize(
    "text,match",
    [
        ("[heading\n", "not valid TOML"),
        ("[compass]\ntopic='/x'\n", "unknown signal"),
        ("[heading]\ntopic='/x'\nconvert='furlongs'\n", "convert"),
        ("[[ranges]]\ntopic='/x'\n", "probe"),
        ("[[ranges]]\ntopic='/x'\nprobe='middle'\n", "middle"),
        ("[heading]\ntopic='/x'\ncolour='red'\n", "unknown key"),
    ],
)
def test_bad_maps_name_the_file_and_the_problem(tmp_path, text, match):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(TopicMapError, match=match) as err:
        load_map(f)
    assert str(f) in str(err.value)


def test_guess_keeps_contract_topics_and_reports_wrong_types():
    topics = {"/compass/heading": "uuv_msgs/msg/Heading", "/heading/plan": "std_msgs/msg/String"}
    m = guess_map(topics)
    assert [s.topic for s in m.for_signal("heading")] == ["/compass/heading"]
    assert not m.for_signal("plan")
    assert any("/heading/plan has type std_msgs/String" in g for g in m.guessed)


def test_the_documented_example_map_is_valid():
    import re

    from tests.logs.paths import REPO

    text = (REPO / "docs" / "logs.md").read_text().split("## Topic maps", 1)[1]
    toml = re.search(r"```toml\n(.*?)```", text, re.S).group(1)
    m = parse_map(toml)
    assert {s.signal for s in m.sources} == {"heading", "target", "ranges", "plan", "control", "thrusters", "config"}
    assert parse_map(m.to_toml()).sources == m.sources
