"""One time axis per log: header stamps on other clocks than log time (uuvlab.logs.ingest.timebase).

The bags are written with rosbags in tmp_path; the expected stamps are worked
out here from what was written, not from uuvlab.
"""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from tests.logs.paths import DATA
from uuvlab.logs import open_log
from uuvlab.logs.inspect import describe
from uuvlab.logs.topicmap import parse_map
from uuvlab.metrics import score_run

S = 1_000_000_000
WALL0 = 1_688_042_870 * S  # the recorder's wall clock at the first message
STORE = get_typestore(Stores.ROS2_HUMBLE)
T = STORE.types

IMU_BOTH = """
[heading]
topic = "/imu"
field = "orientation"
convert = "enu_quat_to_heading"
[target]
topic = "/imu"
field = "orientation"
convert = "enu_quat_to_heading"
"""


def _stamp(ns: int):
    return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=ns // S, nanosec=ns % S), frame_id="")


def _imu(stamp_ns: int, compass_deg: float):
    yaw = math.radians(90.0 - compass_deg)  # compass -> ENU yaw
    q = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))
    v3 = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    cov = np.zeros(9)
    msg = T["sensor_msgs/msg/Imu"](
        header=_stamp(stamp_ns),
        orientation=q,
        orientation_covariance=cov,
        angular_velocity=v3,
        angular_velocity_covariance=cov,
        linear_acceleration=v3,
        linear_acceleration_covariance=cov,
    )
    return STORE.serialize_cdr(msg, "sensor_msgs/msg/Imu")


def _write(path, topics: dict[str, list[tuple[int, int, float]]], storage=StoragePlugin.SQLITE3):
    """A ROS 2 bag of Imu topics: per topic (log_time_ns, stamp_ns, compass_deg) messages."""
    with Writer(path, version=8, storage_plugin=storage) as w:
        conns = {t: w.add_connection(t, "sensor_msgs/msg/Imu", typestore=STORE) for t in topics}
        rows = sorted((lt, t, st, deg) for t, msgs in topics.items() for lt, st, deg in msgs)
        for lt, t, st, deg in rows:
            w.write(conns[t], lt, _imu(st, deg))
    return path


def _issues(log, code):
    return [i for i in log.issues if i.code == code]


def _in_span(log):
    for name, df in log.tables.items():
        if len(df):
            assert df["t_s"].min() >= 0.0 and df["t_s"].max() <= log.meta.duration_s + 1e-9, name


def test_zero_stamps_with_heading_and_target_on_one_imu_give_zero_deviation(tmp_path):
    # the bad case of issue 14: every header stamp 0, heading and target both the IMU: deviation 0 everywhere
    degs = [10.0 + 7.0 * k for k in range(40)]
    bag = _write(tmp_path / "zero", {"/imu": [(WALL0 + k * S // 10, 0, d) for k, d in enumerate(degs)]})
    log = open_log(bag, parse_map(IMU_BOTH), cache=False)
    assert log.meta.time_base == "log_time"
    found = _issues(log, "stamp-timebase")
    assert len(found) == 1 and found[0].topic == "/imu" and "0" in found[0].message
    assert log.heading["stamp_ns"].tolist() == [WALL0 + k * S // 10 for k in range(40)]
    assert log.heading["t_s"].to_numpy() == pytest.approx([k / 10 for k in range(40)])
    _in_span(log)
    sc = score_run(log).figures
    assert sc["max_abs_deviation_deg"] == 0.0 and sc["mean_deviation_deg"] == 0.0 and sc["std_deviation_deg"] == 0.0
    assert "/imu" in describe(log) and "time base: log time" in describe(log)


def test_sim_time_from_zero_is_shifted_onto_log_time_keeping_the_topics_in_step(tmp_path):
    # Gazebo: header stamps in simulated time from 0, log time in wall clock; two topics on the sim clock,
    # recorded with different latencies (2 ms, 9 ms); the target lags the heading by 0.05 s of sim time
    head = [(WALL0 + k * S // 10 + 2_000_000, k * S // 10, 100.0) for k in range(50)]
    tgt = [(WALL0 + k * S // 2 + 50_000_000 + 9_000_000, k * S // 2 + 50_000_000, 100.0 + k) for k in range(10)]
    bag = _write(tmp_path / "sim", {"/odom": head, "/ref": tgt}, StoragePlugin.MCAP)
    m = parse_map(IMU_BOTH.replace('"/imu"', '"/ref"').replace('"/ref"', '"/odom"', 1))
    log = open_log(bag, m, cache=False)
    assert log.meta.time_base == "log_time"
    (issue,) = _issues(log, "stamp-timebase")  # one clock: one issue naming both topics and the shift
    assert "shifted by +1688042870.002 s" in issue.message and "/odom, /ref" in issue.message
    # one shift for the one clock: the smallest lag (2 ms), so stamp differences between topics are kept
    shift = WALL0 + 2_000_000
    assert log.heading["stamp_ns"].tolist() == [k * S // 10 + shift for k in range(50)]
    assert log.target["stamp_ns"].tolist() == [k * S // 2 + 50_000_000 + shift for k in range(10)]
    _in_span(log)
    sc = score_run(log, window=None).figures
    assert 0.0 <= sc["window_start_s"] <= log.meta.duration_s
    assert sc["settling_time_s"] is None or sc["settling_time_s"] >= 0.0


def test_one_topic_stamped_since_boot_is_shifted_alone(tmp_path):
    boot = 3600 * S  # the sensor's clock started an hour before the first log time
    head = [(WALL0 + k * S // 10, boot + k * S // 10, 50.0) for k in range(30)]
    tgt = [(WALL0 + k * S, WALL0 + k * S, 50.0) for k in range(3)]
    bag = _write(tmp_path / "boot", {"/imu": head, "/tgt": tgt})
    m = parse_map(IMU_BOTH.replace('"/imu"', '"/tgt"').replace('"/tgt"', '"/imu"', 1))
    log = open_log(bag, m, cache=False)
    found = _issues(log, "stamp-timebase")
    assert [i.topic for i in found] == ["/imu"]
    assert log.heading["stamp_ns"].tolist() == [WALL0 + k * S // 10 for k in range(30)]
    assert log.target["stamp_ns"].tolist() == [WALL0 + k * S for k in range(3)]  # untouched


def test_a_drifting_clock_falls_back_to_log_time(tmp_path):
    # a simulator at half real time: the stamps advance 0.05 s per 0.1 s of log time
    head = [(WALL0 + k * S // 10, k * S // 20, 30.0) for k in range(200)]
    bag = _write(tmp_path / "drift", {"/imu": head})
    log = open_log(bag, parse_map(IMU_BOTH), cache=False)
    (issue,) = _issues(log, "stamp-timebase")
    assert "drift" in issue.message
    assert log.heading["stamp_ns"].tolist() == [lt for lt, _, _ in head]


def test_stamps_on_the_log_clock_are_left_alone(tmp_path):
    head = [(WALL0 + k * S // 10 + 3_000_000, WALL0 + k * S // 10, 30.0 + k) for k in range(20)]
    bag = _write(tmp_path / "same", {"/imu": head})
    log = open_log(bag, parse_map(IMU_BOTH), cache=False)
    assert log.meta.time_base == "header" and not _issues(log, "stamp-timebase")
    assert log.heading["stamp_ns"].tolist() == [st for _, st, _ in head]
    # the first stamp is 3 ms before the first log time: t_s still starts at 0
    assert log.heading["t_s"].iloc[0] == 0.0 and log.meta.duration_s == pytest.approx(1.9 + 0.003)


def test_a_single_wild_stamp_gets_its_log_time(tmp_path):
    head = [(WALL0 + k * S // 10, WALL0 + k * S // 10, 30.0) for k in range(20)]
    head[7] = (head[7][0], 5 * S, 30.0)  # one stamp from 1970
    bag = _write(tmp_path / "wild", {"/imu": head})
    log = open_log(bag, parse_map(IMU_BOTH), cache=False)
    (issue,) = _issues(log, "stamp-timebase")
    assert "1 stamp" in issue.message
    assert log.heading["stamp_ns"].tolist() == [lt for lt, _, _ in head]
    _in_span(log)


def test_uuvlab_datasets_keep_their_header_axis():
    log = open_log(DATA.parent.parent / "datasets" / "paper" / "case-1.bag", cache=False)
    assert log.meta.time_base == "header" and not _issues(log, "stamp-timebase")
    _in_span(log)


def test_public_ros2_coverage_bag_lies_in_its_span(tmp_path):
    # rosbags-rs' coverage bag (tests/data/PROVENANCE.tsv): stamps 4 s and 13 s before their log times
    src = DATA / "public" / "rosbags-rs-sqlite3"
    bag = shutil.copytree(src, tmp_path / "cov")
    m = parse_map(IMU_BOTH.replace('"/imu"', '"/test/sensor_msgs/imu"'))
    log = open_log(bag, m, cache=False)
    assert len(log.heading) == 2
    _in_span(log)
    # Two readings 61 ms apart: below Table 6's stated minimum (10 readings over 1 s), so not
    # evaluated with the reason, never a PASS on a std of two samples (issue 26, H8)
    sc = score_run(log).figures
    assert sc["max_abs_deviation_deg"] is None
    assert sc["not_evaluated_reason"].startswith("the window holds 2 readings over 0.0606 s")


def _shared_logs() -> list:
    """The shared public logs (files and ROS 2 bag folders), the conformance suite's 416 variants aside."""
    import os

    from tests.logs.paths import PUBLIC

    out = []
    for dirpath, dirnames, filenames in os.walk(PUBLIC):
        dirnames[:] = sorted(d for d in dirnames if d != "mcap-conformance")
        if "metadata.yaml" in filenames:
            out.append(dirpath)
            continue
        out += [os.path.join(dirpath, f) for f in filenames if f.endswith((".bag", ".mcap", ".db3"))]
    return out


def test_every_shared_public_log_lies_in_its_span():
    from uuvlab.logs.errors import LogError

    opened = 0
    for path in _shared_logs():
        try:
            log = open_log(path, cache=False)
        except LogError:
            continue  # the unreadable ones are refused with one line (tests/logs/test_public_logs.py)
        opened += 1
        assert log.meta.time_base in ("header", "log_time"), path
        for name, df in log.tables.items():
            if len(df):
                assert df["t_s"].min() >= 0.0 and df["t_s"].max() <= log.meta.duration_s + 1e-9, (path, name)
    assert opened >= 20


def test_stamps_split_into_two_far_clusters_fall_back_to_log_time():
    # Found by the fuzz target (a mutated bag): an even count of stamps whose offsets from log time
    # form two clusters far apart puts the median between them, near none of the stamps.
    from uuvlab.logs.ingest.timebase import S, classify

    log_time = np.array([100, 101, 102, 103], dtype=np.int64) * S
    stamp = log_time - np.array([0, 0, 100, 100], dtype=np.int64) * S
    clock, med = classify("/t", stamp, log_time)
    assert clock.kind == "log_time" and "no one clock" in clock.reason
    assert med == 50.0
