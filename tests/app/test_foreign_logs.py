"""The dashboard on foreign logs: the Logs page's map form (dropdowns of what the log holds) and the Mission page.

A Gazebo-style BlueROV2 bag (tests/logs/gazebo.py, written with rosbags) is the
library; the form remaps its heading from the estimator to the IMU, and the
saved map, the re-read log and the Mission page follow.
"""

from __future__ import annotations

import base64
import json

import numpy as np
import pytest
from streamlit.testing.v1 import AppTest

from tests.logs import foreign as fx
from tests.logs import gazebo as gz
from uuvlab.logs import open_log, sha256_of
from uuvlab.logs.topicmap import load_map

from .conftest import APP


@pytest.fixture
def gz_library(workspace_env, tmp_path, monkeypatch):
    ds = tmp_path / "ds"
    ds.mkdir()
    bag = gz.write_gazebo_bag(ds / "bluerov2", duration_s=12.0)
    monkeypatch.setenv("UUVLAB_DATASETS", str(ds))
    return bag


def _values(values) -> np.ndarray:
    """A Plotly trace's array (a list, or plotly's base64 typed array) as numpy."""
    if isinstance(values, dict) and "bdata" in values:
        return np.frombuffer(base64.b64decode(values["bdata"]), dtype=values["dtype"])
    return np.asarray(values if values is not None else [])


def _app(bag) -> AppTest:
    at = AppTest.from_file(str(APP), default_timeout=120)
    at.run()
    assert not at.exception
    at.sidebar.selectbox(key="log_sha").set_value(sha256_of(bag)).run()
    assert not at.exception
    return at


def test_the_map_form_offers_the_logs_topics_and_fields_and_saves_a_map(gz_library, workspace_env):
    bag, sha = gz_library, sha256_of(gz_library)
    at = _app(bag)
    topic = at.selectbox(key=f"form_heading_topic_{sha}")
    assert topic.value == gz.ESTIMATE  # the guess, shown in the form
    assert set(topic.options) >= {gz.IMU, gz.ESTIMATE, gz.GROUND_TRUTH, gz.REFERENCE, "(not mapped)"}
    topic.set_value(gz.IMU).run()
    assert not at.exception
    field = at.selectbox(key=f"form_heading_field_{sha}_{gz.IMU}")
    assert field.value == "orientation" and "angular_velocity.z" in field.options  # the IMU's own fields
    assert at.selectbox(key=f"form_heading_conv_{sha}_{gz.IMU}").value == "enu_quat_to_heading"
    at.button(key=f"form_save_{sha}").click().run()
    assert not at.exception and not at.error
    saved = load_map(workspace_env / "maps" / f"{sha}.toml")
    (h,) = saved.for_signal("heading")
    assert (h.topic, h.field, h.convert) == (gz.IMU, "orientation", "enu_quat_to_heading")
    assert saved.for_signal("target")[0].topic == gz.REFERENCE  # the signals not in the form are kept
    assert [s.topic for s in saved.for_signal("thrusters")] == list(gz.THRUSTERS)
    assert {s.unit for s in saved.for_signal("thrusters")} == {"normalised"}  # the form's unit, as read
    # the page shows the log as read with the new map: the TOML editor beside the form holds it
    assert f'topic = "{gz.IMU}"' in at.text_area(key=f"map_{sha}").value


def test_mission_page_scores_the_gazebo_bag_with_plots_of_data(gz_library):
    at = _app(gz_library)
    at.switch_page("views/mission.py").run()
    assert not at.exception and not at.error
    metrics = {m.label: m.value for m in at.metric}
    assert any("max" in k for k in metrics), metrics
    charts = at.get("plotly_chart")
    assert charts
    drawn = 0
    for chart in [c for c in charts if str(c.key) in ("fig_heading", "fig_timeline")]:
        # the figures over time: the sim clock put onto the log's axis, so points at 0..12 s (not at -1.7e9 s)
        for tr in json.loads(chart.proto.spec).get("data", []):
            xs = _values(tr.get("x"))
            if len(xs) and np.issubdtype(xs.dtype, np.number):
                drawn += 1
                assert xs.min() >= 0.0 and xs.max() <= 12.0
    assert drawn > 0


def test_mission_page_heading_only_log_a_note_then_a_target_input(workspace_env, tmp_path, monkeypatch):
    ds = tmp_path / "ds"
    ds.mkdir()
    bag = gz.write_imu_only(ds / "imu-only", 50.0, 4.0)
    monkeypatch.setenv("UUVLAB_DATASETS", str(ds))
    at = _app(bag)
    at.switch_page("views/mission.py").run()
    assert not at.exception and not at.error, [e.value for e in at.error]  # a note, not a red error
    assert any("no target heading in the log" in i.value for i in at.info)
    (chart,) = at.get("plotly_chart")  # the heading is still shown: 40 readings at 50 deg
    assert list(_values(json.loads(chart.proto.spec)["data"][0]["y"])) == [50.0] * 40
    at.number_input(key=f"target_{sha256_of(bag)}").set_value(49.0).run()
    assert not at.exception and not at.error
    metrics = {m.label: m.value for m in at.metric}
    # heading 50 deg against 49 deg everywhere: e = +1 deg at each of the 40 readings (inside the 2 deg band)
    assert [v for k, v in metrics.items() if k.startswith("max")] == ["1.000"], metrics
    assert any("fixed 49 deg" in c.value for c in at.caption)


@pytest.fixture
def helix_library(workspace_env, tmp_path, monkeypatch):
    """The helical tracking bag (tests/logs/foreign.py): ground truth the only heading, normalised thrusters."""
    ds = tmp_path / "ds"
    ds.mkdir()
    bag = fx.write_tracking_bag(ds / "helix", duration_s=12.0)
    monkeypatch.setenv("UUVLAB_DATASETS", str(ds))
    return bag


def _texts(at: AppTest) -> str:
    kinds = ("markdown", "caption", "info", "warning", "error", "subheader")
    return "\n".join(str(e.value) for k in kinds for e in getattr(at, k))


def test_mission_page_names_mapped_ground_truth_and_normalised_thrust(helix_library):
    at = _app(helix_library)
    at.switch_page("views/mission.py").run()
    assert not at.exception and not at.error, [e.value for e in at.error]
    text = _texts(at)
    assert "not a simulated run" not in text  # its ground truth is mapped (issue 23)
    assert "path in the tunnel (ground truth is mapped, but a pose gives no lateral offset without the tunnel)" in text
    tabs = next(k for k in at.session_state if str(k).startswith("mission_tabs_"))
    at.session_state[tabs] = "Thrusts"
    at.run()
    assert not at.exception
    (fig,) = [json.loads(c.proto.spec) for c in at.get("plotly_chart") if c.key == "fig_thrusts"]
    assert fig["layout"]["yaxis"]["title"]["text"] == "thrust command (normalised, -1..1)"
    limits = [sh for sh in fig["layout"].get("shapes", []) if abs(float(sh.get("y0") or 0.0)) == 45.0]
    assert not limits  # no 45 N allocator limit beside normalised commands


def test_logs_page_issue_counts_agree(workspace_env, tmp_path, monkeypatch):
    """A heading that sweeps like a sonar head: one damage issue among several; the note and the metric agree."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    ds = tmp_path / "ds"
    ds.mkdir()
    path = ds / "sweep"
    with Writer(path, version=8, storage_plugin=StoragePlugin.SQLITE3) as w:
        c = w.add_connection("/head/yaw_deg", "std_msgs/msg/Float64", typestore=store)
        for k in range(60):
            msg = store.types["std_msgs/msg/Float64"](data=(300.0 + 1.8 * k) % 360.0)
            w.write(c, gz.WALL0 + k * gz.S // 10, store.serialize_cdr(msg, "std_msgs/msg/Float64"))
    monkeypatch.setenv("UUVLAB_DATASETS", str(ds))
    log = open_log(path, cache=False)
    total = len(log.issues)
    assert [i.code for i in log.issues].count("heading-suspect") == 1 and total > 1
    at = _app(path)
    assert not at.exception
    metrics = {m.label: m.value for m in at.metric}
    assert metrics["issues"] == str(total)
    (note,) = [str(w.value) for w in at.warning if "damage issue" in str(w.value)]
    assert f"read with 1 damage issue ({total} issues in all: see the Issues on the Logs page)" in note
