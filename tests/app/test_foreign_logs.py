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

from tests.logs import gazebo as gz
from uuvlab.logs import sha256_of
from uuvlab.logs.topicmap import load_map

from .conftest import APP


@pytest.fixture
def gz_library(workspace_env, tmp_path, monkeypatch):
    ds = tmp_path / "ds"
    ds.mkdir()
    bag = gz.write_gazebo_bag(ds / "bluerov2", duration_s=12.0)
    monkeypatch.setenv("UUVLAB_DATASETS", str(ds))
    return bag


def _points(values) -> int:
    """How many values a Plotly trace's array holds (a list, or plotly's base64 typed array)."""
    if isinstance(values, dict) and "bdata" in values:
        return len(base64.b64decode(values["bdata"])) // np.dtype(values["dtype"]).itemsize
    return len(values or [])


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
    for chart in charts:  # every figure drawn has a trace with points (the sim clock put onto the log's axis)
        fig = json.loads(chart.proto.spec)
        sizes = [_points(tr.get("y")) for tr in fig.get("data", [])]
        assert any(n > 0 for n in sizes), fig.get("layout", {}).get("title")
