"""The Logs page's map form for every signal: the four tunnel probes and the thrusters (issue 14).

A Gazebo-style bag written here with rosbags (tests/logs/gazebo.py's types and
messages): an estimator, a reference, four per-thruster FloatStamped inputs
and four sensor_msgs/Range echo sounders under names the guesser cannot tie to
a probe. The form assigns the probes and (in reverse order) the thrusters; the
saved map, read back with uuvlab.logs.open_log, gives tables holding exactly
the values written to the chosen topics.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from streamlit.testing.v1 import AppTest

from tests.logs import gazebo as gz
from uuvlab.logs import open_log, sha256_of
from uuvlab.logs.topicmap import load_map
from uuvlab.onboard import PROBES

from .conftest import APP

BIN = Path(__file__).parents[1] / "data" / "ardusub" / "small.BIN"

S = gz.S
N = 30  # 3 s at 10 Hz
ECHO = tuple(f"/bluerov2/echo_{c}" for c in "abcd")
#: the form's choice: probe -> echo sounder, thruster k -> input topic (reversed, unlike the guess)
PROBE_TOPIC = dict(zip(PROBES, (ECHO[2], ECHO[0], ECHO[3], ECHO[1])))
THRUSTER_TOPIC = {k: gz.THRUSTERS[4 - k] for k in range(1, 5)}


def thrust(j: int, k: int) -> float:
    """What input topic j carries at sample k."""
    return float(j + 1) + k / 100.0


def echo_m(i: int, k: int) -> float:
    """What echo sounder i reads at sample k, in metres."""
    return 1.0 + i + k / 100.0


def write_bag(path: Path) -> Path:
    """The bag described above (ROS 2, MCAP storage); header stamps simulated time from 0, log time wall clock."""
    store = gz.typestore()
    T = store.types
    with Writer(path, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        c = {t: w.add_connection(t, "nav_msgs/msg/Odometry", typestore=store) for t in (gz.ESTIMATE, gz.REFERENCE)}
        c |= {t: w.add_connection(t, gz.FLOAT_STAMPED, typestore=store) for t in gz.THRUSTERS}
        c |= {t: w.add_connection(t, "sensor_msgs/msg/Range", typestore=store) for t in ECHO}
        for k in range(N):
            sim = k * S // 10
            wall = gz.WALL0 + sim + 3_000_000
            hdr = gz._header(store, sim)
            w.write(c[gz.ESTIMATE], wall, gz._odom(store, sim, gz.heading_at(sim / S)))
            w.write(c[gz.REFERENCE], wall + 1000, gz._odom(store, sim, 60.0))
            for j, t in enumerate(gz.THRUSTERS):
                msg = T[gz.FLOAT_STAMPED](header=hdr, data=thrust(j, k))
                w.write(c[t], wall + 2000 + j, store.serialize_cdr(msg, gz.FLOAT_STAMPED))
            for i, t in enumerate(ECHO):
                rng = T["sensor_msgs/msg/Range"](
                    header=hdr, radiation_type=0, field_of_view=0.1, min_range=0.3, max_range=30.0, range=echo_m(i, k)
                )
                w.write(c[t], wall + 3000 + i, store.serialize_cdr(rng, "sensor_msgs/msg/Range"))
    return path


@pytest.fixture
def echo_bag(workspace_env, tmp_path, monkeypatch):
    ds = tmp_path / "ds"
    ds.mkdir()
    bag = write_bag(ds / "echo")
    monkeypatch.setenv("UUVLAB_DATASETS", str(ds))
    return bag


def test_form_maps_probes_and_thrusters_and_the_tables_hold_their_values(echo_bag, workspace_env):
    sha = sha256_of(echo_bag)
    at = AppTest.from_file(str(APP), default_timeout=120)
    at.run()
    at.sidebar.selectbox(key="log_sha").set_value(sha).run()
    assert not at.exception
    assert at.selectbox(key=f"form_thrusters_mode_{sha}").value == "one topic per thruster"  # the guess
    assert at.selectbox(key=f"form_thruster1_{sha}_topic").value == gz.THRUSTERS[0]
    for probe, topic in PROBE_TOPIC.items():
        box = at.selectbox(key=f"form_range_{probe}_{sha}_topic")
        assert box.value == "(not mapped)" and set(ECHO) <= set(box.options)
        box.set_value(topic).run()
        field = at.selectbox(key=f"form_range_{probe}_{sha}_field_{topic}")
        assert field.value == "range" and "max_range" in field.options  # the Range's own fields
    for k, topic in THRUSTER_TOPIC.items():
        at.selectbox(key=f"form_thruster{k}_{sha}_topic").set_value(topic).run()
        assert at.selectbox(key=f"form_thruster{k}_{sha}_field_{topic}").value == "data"
        assert at.selectbox(key=f"form_thruster{k}_{sha}_stamp_{topic}").value == "header"
    assert not at.exception
    at.button(key=f"form_save_{sha}").click().run()
    assert not at.exception and not at.error

    saved = load_map(workspace_env / "maps" / f"{sha}.toml")
    got = {s.probe: (s.topic, s.field, s.min_field, s.max_field) for s in saved.for_signal("ranges")}
    assert got == {p: (t, "range", "min_range", "max_range") for p, t in PROBE_TOPIC.items()}
    assert {s.thruster: s.topic for s in saved.for_signal("thrusters")} == THRUSTER_TOPIC
    assert saved.for_signal("target")[0].topic == gz.REFERENCE  # the value signals kept as the form showed them
    assert f'topic = "{ECHO[2]}"' in at.text_area(key=f"map_{sha}").value  # the page re-read the log with it

    log = open_log(echo_bag, saved, cache=False)
    ranges = log.ranges
    for probe, topic in PROBE_TOPIC.items():
        rows = ranges[ranges.probe == probe]
        i = ECHO.index(topic)
        assert np.allclose(rows.range_m.to_numpy(), [echo_m(i, k) for k in range(N)])
        # the limits from the Range's own fields (float32 on the wire)
        assert np.allclose(rows.min_range_m.to_numpy(), 0.3) and set(rows.max_range_m) == {30.0}
    th = log.thrusters
    for k, topic in THRUSTER_TOPIC.items():
        j = gz.THRUSTERS.index(topic)
        column = th[f"t{k}_n"].dropna().to_numpy()
        assert np.allclose(np.unique(column), [thrust(j, s) for s in range(N)])


ARRAY = "/bluerov2/pwm_out"


def write_array_bag(path: Path) -> Path:
    """An estimator, a reference and all four thruster commands in one Float64MultiArray named unlike thrusters."""
    store = gz.typestore()
    T = store.types
    with Writer(path, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        c = {t: w.add_connection(t, "nav_msgs/msg/Odometry", typestore=store) for t in (gz.ESTIMATE, gz.REFERENCE)}
        c[ARRAY] = w.add_connection(ARRAY, "std_msgs/msg/Float64MultiArray", typestore=store)
        layout = T["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
        for k in range(N):
            sim = k * S // 10
            wall = gz.WALL0 + sim + 3_000_000
            w.write(c[gz.ESTIMATE], wall, gz._odom(store, sim, gz.heading_at(sim / S)))
            w.write(c[gz.REFERENCE], wall + 1000, gz._odom(store, sim, 60.0))
            msg = T["std_msgs/msg/Float64MultiArray"](layout=layout, data=np.array([thrust(j, k) for j in range(4)]))
            w.write(c[ARRAY], wall + 2000, store.serialize_cdr(msg, "std_msgs/msg/Float64MultiArray"))
    return path


def test_form_maps_one_array_topic_to_all_four_thrusters(workspace_env, tmp_path, monkeypatch):
    ds = tmp_path / "ds"
    ds.mkdir()
    bag = write_array_bag(ds / "array")
    monkeypatch.setenv("UUVLAB_DATASETS", str(ds))
    sha = sha256_of(bag)
    at = AppTest.from_file(str(APP), default_timeout=120)
    at.run()
    at.sidebar.selectbox(key="log_sha").set_value(sha).run()
    mode = at.selectbox(key=f"form_thrusters_mode_{sha}")
    assert mode.value == "(not mapped)"  # nothing named like a thruster: no guess
    mode.set_value("one array topic").run()
    at.selectbox(key=f"form_thrusters_{sha}_topic").set_value(ARRAY).run()
    assert at.selectbox(key=f"form_thrusters_{sha}_field_{ARRAY}").value == "data"
    assert at.selectbox(key=f"form_thrusters_{sha}_stamp_{ARRAY}").value == "log_time"  # no header on the type
    at.button(key=f"form_save_{sha}").click().run()
    assert not at.exception and not at.error

    saved = load_map(workspace_env / "maps" / f"{sha}.toml")
    (src,) = saved.for_signal("thrusters")
    assert (src.topic, src.field, src.thruster, src.stamp) == (ARRAY, "data", 0, "log_time")
    th = open_log(bag, saved, cache=False).thrusters
    assert len(th) == N
    for j in range(4):
        assert np.allclose(th[f"t{j + 1}_n"].to_numpy(), [thrust(j, k) for k in range(N)])


def test_form_offers_a_dataflash_messages_own_fields(workspace_env, tmp_path, monkeypatch):
    """small.BIN's raw topics are unknown to the ROS typestore: the form lists the fields the log defines."""
    from pymavlink import DFReader

    ds = tmp_path / "ds"
    ds.mkdir()
    shutil.copyfile(BIN, ds / BIN.name)
    monkeypatch.setenv("UUVLAB_DATASETS", str(ds))
    sha = sha256_of(BIN)
    at = AppTest.from_file(str(APP), default_timeout=120)
    at.run()
    at.sidebar.selectbox(key="log_sha").set_value(sha).run()
    at.selectbox(key=f"form_target_topic_{sha}").set_value("/AHR2").run()
    field = at.selectbox(key=f"form_target_field_{sha}_/AHR2")
    assert {"Roll", "Pitch", "Yaw", "TimeUS"} <= set(field.options) and "data" not in field.options
    field.set_value("Yaw").run()
    assert at.selectbox(key=f"form_target_stamp_{sha}_/AHR2").value == "header"  # the raw topics carry one
    at.button(key=f"form_save_{sha}").click().run()
    assert not at.exception and not at.error

    (src,) = load_map(workspace_env / "maps" / f"{sha}.toml").for_signal("target")
    assert (src.topic, src.field, src.stamp) == ("/AHR2", "Yaw", "header")
    r = DFReader.DFReader_binary(str(BIN))
    yaw = []
    while (m := r.recv_match(type="AHR2")) is not None:
        yaw.append(m.Yaw % 360.0)
    log = open_log(ds / BIN.name, workspace_env / "maps" / f"{sha}.toml", cache=False)
    assert np.allclose(log.target.heading_deg.to_numpy(), yaw)
