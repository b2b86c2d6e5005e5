"""A foreign log: the vehicle's signals under other topic names and types,
replayed through a topic map. Written with rosbags directly, not our writers."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

from uuvlab.logs import open_log
from uuvlab.onboard import PROBES
from uuvlab.replay import NOTHING_TO_COMPARE, ReplayError, replay

from ..onboard import geometry as g

NAMES = {"bow_right": "front_right", "stern_right": "rear_right", "bow_left": "front_left", "stern_left": "rear_left"}
MAP = "\n".join(
    [
        f'[[ranges]]\ntopic = "/rov/sonar/{NAMES[p]}"\nprobe = "{p}"\nfield = "range"\n'
        f'min_field = "min_range"\nmax_field = "max_range"\n'
        for p in PROBES
    ]
    + ['[heading]\ntopic = "/rov/compass_deg"\nfield = "data"\nstamp = "log_time"\n']
)


def write_foreign_bag(path: Path, with_ranges: bool = True) -> None:
    store = get_typestore(Stores.ROS1_NOETIC)
    Range, Header, Time, Float64 = (
        store.types[n]
        for n in ("sensor_msgs/msg/Range", "std_msgs/msg/Header", "builtin_interfaces/msg/Time", "std_msgs/msg/Float64")
    )
    with Writer(path) as w:
        compass = w.add_connection("/rov/compass_deg", "std_msgs/msg/Float64", typestore=store)
        sonar = {
            p: w.add_connection(f"/rov/sonar/{NAMES[p]}", "sensor_msgs/msg/Range", typestore=store) for p in PROBES
        }
        t0 = 1_700_000_000_000_000_000
        for k in range(300):
            t = t0 + k * 100_000_000
            heading = (355.0 + 5.0 * math.sin(k / 30.0)) % 360.0
            w.write(compass, t, store.serialize_ros1(Float64(data=heading), "std_msgs/msg/Float64"))
            if not with_ranges:
                continue
            ranges = g.ranges(g.Pose(0.0, -0.8 + k * 0.002, heading, 3.25, 0.4))
            for j, (p, r) in enumerate(zip(PROBES, ranges)):
                ts = t + (j + 1) * 10_000_000
                stamp = Time(sec=ts // 1_000_000_000, nanosec=ts % 1_000_000_000)
                msg = Range(
                    header=Header(seq=k, stamp=stamp, frame_id=p),
                    radiation_type=0,
                    field_of_view=0.1,
                    min_range=0.2,
                    max_range=10.0,
                    range=np.float32(r),
                )
                w.write(sonar[p], ts, store.serialize_ros1(msg, "sensor_msgs/msg/Range"))


def test_foreign_topics_replay_through_a_topic_map(tmp_path: Path) -> None:
    bag = tmp_path / "foreign.bag"
    write_foreign_bag(bag)
    topic_map = tmp_path / "rov.toml"
    topic_map.write_text(MAP)
    log = open_log(bag, topic_map=topic_map, cache=False)
    assert len(log.ranges) == 1200 and len(log.heading) == 300
    result = replay(log)
    assert result.verdict == NOTHING_TO_COMPARE and result.order == "log"
    assert len(result.plan) == 300 and len(result.control) == 300
    # The plans see the scripted geometry: the bow starts ~0.8 m left of the axis.
    first = result.plan.iloc[0]
    assert first["status"] == "OK"
    assert first["lateral_offset_m"] == pytest.approx(
        -0.8 + 0.4 * math.sin(math.radians(first["alpha1_deg"] * -1)), abs=0.01
    )


def test_foreign_log_without_ranges_names_what_is_missing(tmp_path: Path) -> None:
    bag = tmp_path / "compass-only.bag"
    write_foreign_bag(bag, with_ranges=False)
    topic_map = tmp_path / "rov.toml"
    topic_map.write_text(MAP)
    with pytest.raises(ReplayError, match="no sonar ranges in the log"):
        replay(open_log(bag, topic_map=topic_map, cache=False))
