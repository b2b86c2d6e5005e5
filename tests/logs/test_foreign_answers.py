"""Guesses that explain themselves, on logs uuvlab did not write (issue 23).

An error topic is never the heading; ground truth stands in, saying so; a
headerless type mapped with the default stamp reads on log time, saying so; a
signal a log did not give is explained with the topic read and the next step.
The logs are written by rosbags (tests/logs/foreign.py); the expected values
are the ones written there.
"""

from __future__ import annotations

import math

import pytest

from tests.logs import foreign as fx
from uuvlab.logs import open_log, parse_map
from uuvlab.logs.explain import why_empty
from uuvlab.logs.guess import HOW, TRUTH_NOTE, guess_map

ODOM = "nav_msgs/msg/Odometry"
NOT_TAKEN = "not taken: /bluerov2/mpc/error (named as an error or residual, not a heading)"


@pytest.fixture(scope="module")
def tracking(tmp_path_factory):
    return fx.write_tracking_bag(tmp_path_factory.mktemp("trk") / "helix")


def test_the_mpc_error_is_not_the_heading_and_ground_truth_stands_in_with_a_note(tracking):
    log = open_log(tracking, cache=False)
    (h,) = log.signal_map.for_signal("heading")
    assert (h.topic, h.field, h.convert) == (fx.GROUND_TRUTH, "pose.pose.orientation", "enu_quat_to_heading")
    said = next(g for g in log.signal_map.guessed if g.startswith("heading:"))
    assert said == (
        f"heading: {fx.GROUND_TRUTH} (nav_msgs/Odometry orientation, ENU quaternion -> compass heading; "
        f"{TRUTH_NOTE}); {NOT_TAKEN}"
    )
    # the ground truth table still reads the same topic
    assert log.signal_map.for_signal("ground_truth")[0].topic == fx.GROUND_TRUTH
    k = 37
    assert log.heading["heading_deg"].iloc[k] == pytest.approx(fx.helix_heading_at(k / 10) - 1.0, abs=1e-9)
    assert log.target["heading_deg"].iloc[k] == pytest.approx(fx.helix_heading_at(k / 10), abs=1e-9)
    assert not [i for i in log.issues if i.code == "heading-suspect"]


@pytest.mark.parametrize("name", ["/rov/mpc/error", "/rov/heading_err", "/rov/yaw_residual", "/rov/heading/diff"])
def test_error_and_residual_names_are_never_a_heading_nor_a_target(name):
    for typ in (ODOM, "std_msgs/msg/Float64", "geometry_msgs/msg/PoseStamped"):
        m = guess_map({name: typ})
        assert not m.for_signal("heading") and not m.for_signal("target")
        (missing,) = [x for x in m.missing if x.startswith("heading:")]
        assert f"not taken: {name} (named as an error or residual, not a heading)" in missing and HOW in missing


def test_ground_truth_is_the_heading_only_when_nothing_measured_is_there():
    m = guess_map({"/rov/pose_gt": ODOM, "/rov/odometry": ODOM})
    assert m.for_signal("heading")[0].topic == "/rov/odometry"
    assert m.for_signal("ground_truth")[0].topic == "/rov/pose_gt"
    said = next(g for g in m.guessed if g.startswith("heading:"))
    assert "other candidates: /rov/pose_gt" in said  # the truth is listed, last, as a candidate


def test_a_headerless_type_mapped_as_stamped_reads_on_log_time_and_says_so(tmp_path):
    bag = fx.write_turtlesim_bag(tmp_path / "turtle.bag")
    given = parse_map(f'[heading]\ntopic = "{fx.TURTLE}"\nfield = "theta"\nconvert = "rad_to_deg"\n')
    log = open_log(bag, given, cache=False)
    assert len(log.heading) == 50
    assert log.heading["heading_deg"].iloc[7] == pytest.approx(math.degrees(fx.turtle_theta_at(7)), abs=1e-9)
    assert log.heading["t_s"].iloc[7] == pytest.approx(0.7, abs=1e-9)  # 10 Hz of log time
    # the map as read says what was done; no message was lost
    assert log.signal_map.for_signal("heading")[0].stamp == "log_time"
    note = "/turtle1/pose: turtlesim/msg/Pose has no header stamp: log time used"
    assert log.meta.time_base == "log_time" and log.meta.time_note == f"log time; {note}"
    (issue,) = [i for i in log.issues if i.code == "stamp-timebase"]
    assert (issue.topic, issue.message) == (fx.TURTLE, "turtlesim/msg/Pose has no header stamp: log time used")
    assert not [i for i in log.issues if i.code == "undecodable"]


def test_why_a_heading_is_absent_names_the_topic_read_and_the_next_step(tmp_path):
    sonar = fx.write_sonar_only_bag(tmp_path / "sonar.bag")
    fix = HOW.replace("map it", "map the heading")
    given = parse_map('[heading]\ntopic = "/vehicle/compass"\nfield = "data"\nstamp = "log_time"\n')
    mapped = open_log(sonar, given, cache=False)
    assert why_empty(mapped, "heading") == (
        f"no compass heading: /vehicle/compass (the topic map's [heading]) is not in the log; {fix}"
    )
    guessed = open_log(sonar, cache=False)
    assert why_empty(guessed, "heading") == f"no compass heading: no topic of the log fits; {fix}"
    target_only = open_log(sonar, parse_map('[target]\ntopic = "/sonar/bow_right"\n'), cache=False)
    assert why_empty(target_only, "heading") == f"no compass heading: the topic map has no [heading] table; {fix}"
    empty = open_log(fx.write_empty_bag(tmp_path / "empty.bag"), cache=False)
    assert why_empty(empty, "heading") == "the log holds no messages"
    assert [i.message for i in empty.issues if i.code == "no-messages"] == ["the log holds no messages"]
