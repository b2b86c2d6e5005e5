"""``uuvlab inspect --suggest-map``: a complete map, alternatives commented, that reads back as the guess."""

from __future__ import annotations

import subprocess
import sys

from tests.logs import gazebo as gz
from uuvlab.logs.guess import guess_map
from uuvlab.logs.suggest import suggest_map
from uuvlab.logs.topicmap import parse_map

TOPICS = {
    gz.ESTIMATE: "nav_msgs/msg/Odometry",
    gz.GROUND_TRUTH: "nav_msgs/msg/Odometry",
    gz.REFERENCE: "nav_msgs/msg/Odometry",
    gz.IMU: "sensor_msgs/msg/Imu",
    **dict.fromkeys(gz.THRUSTERS, gz.FLOAT_STAMPED),
}


def test_the_suggestion_parses_as_the_guessed_map_with_the_alternatives_as_comments():
    text = suggest_map(TOPICS, "rov.bag")
    assert parse_map(text).sources == guess_map(TOPICS).sources
    assert "# alternative: /bluerov2/imu" in text and '# topic = "/bluerov2/imu"' in text
    # the commented alternative, uncommented, is a map of its own: the IMU as heading
    lines = text.splitlines()
    at = lines.index(next(x for x in lines if x.startswith("# alternative: /bluerov2/imu")))
    block = [x[2:] for x in lines[at + 1 : at + 5]]
    (h,) = parse_map("\n".join(block)).for_signal("heading")
    assert (h.topic, h.field) == (gz.IMU, "orientation")


def test_inspect_suggest_map_prints_it(tmp_path):
    bag = gz.write_gazebo_bag(tmp_path / "gz", duration_s=2.0)
    r = subprocess.run(
        [sys.executable, "-m", "uuvlab.cli", "inspect", str(bag), "--suggest-map", "--no-cache"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    m = parse_map(r.stdout)
    assert {s.signal for s in m.sources} >= {"heading", "target", "thrusters", "ground_truth"}
    assert "# ranges bow_right: no topic fits" in r.stdout
