"""Units follow the data (issue 23): what the thrusters table's numbers are, from the map, the reader, the type.

uuvlab's own logs hold newtons; ArduSub's reader gives normalised commands on
/thrusters/command and the raw PWM on /RCOU; a Gazebo thruster plugin's inputs
are normalised. The logs are written here (uuvlab's writer, rosbags'), or are
tests/data's small.BIN (pymavlink reads its PWM for the expected values).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.logs import foreign as fx
from tests.logs import gazebo as gz
from uuvlab.logs import open_log, parse_map
from uuvlab.logs.errors import TopicMapError
from uuvlab.logs.units import THRUST_UNITS, thrust_label
from uuvlab.logs.writers import write_log
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario

BIN = Path(__file__).resolve().parents[1] / "data" / "ardusub" / "small.BIN"


def test_uuvlabs_own_thrusts_are_newtons(tmp_path):
    run = simulate(get_scenario("pool-case-1"), seed=1, duration_s=2.0)
    log = open_log(write_log(run.records, tmp_path / "own.bag", "ros1"), cache=False)
    assert (log.thrust_unit, log.thrust_in_newtons) == ("N", True)
    assert thrust_label(log.thrust_unit) == "thrust (N)"


def test_gazebo_thruster_inputs_are_normalised_and_the_guess_says_so(tmp_path):
    log = open_log(fx.write_tracking_bag(tmp_path / "helix", duration_s=3.0), cache=False)
    assert (log.thrust_unit, log.thrust_in_newtons) == ("normalised", False)
    assert {s.unit for s in log.signal_map.for_signal("thrusters")} == {"normalised"}
    assert 'unit = "normalised"' in log.signal_map.to_toml()  # a saved guess keeps it
    said = next(g for g in log.signal_map.guessed if g.startswith("thrusters:"))
    assert "one topic per thruster, normalised inputs" in said


def test_the_map_says_the_unit_and_wins(tmp_path):
    bag = gz.write_gazebo_bag(tmp_path / "gz", duration_s=2.0, sonar=False)
    text = "".join(
        f'[[thrusters]]\ntopic = "{t}"\nfield = "data"\nthruster = {k + 1}\nunit = "N"\n'
        for k, t in enumerate(gz.THRUSTERS)
    )
    log = open_log(bag, parse_map(text), cache=False)
    assert log.thrust_unit == "N" and len(log.thrusters) == 20
    # the same floats mapped without a unit: the Gazebo plugin's type says normalised
    plain = open_log(bag, parse_map(text.replace('unit = "N"\n', "")), cache=False)
    assert plain.thrust_unit == "normalised"


def test_a_foreign_float_array_of_no_known_unit_is_unknown(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    T = store.types
    path = tmp_path / "arr"
    with Writer(path, version=8, storage_plugin=StoragePlugin.SQLITE3) as w:
        c = w.add_connection("/thrusters/cmd", "std_msgs/msg/Float32MultiArray", typestore=store)
        for k in range(5):
            layout = T["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
            msg = T["std_msgs/msg/Float32MultiArray"](layout=layout, data=__import__("numpy").ones(4, "float32"))
            w.write(c, gz.WALL0 + k * gz.S // 10, store.serialize_cdr(msg, "std_msgs/msg/Float32MultiArray"))
    log = open_log(path, cache=False)
    assert len(log.thrusters) == 5 and log.thrust_unit == "unknown"
    assert thrust_label(log.thrust_unit) == "thrust command (unit unknown)"


def test_ardusub_commands_are_normalised_and_its_raw_pwm_is_microseconds():
    from pymavlink import DFReader

    log = open_log(BIN, cache=False)
    assert (log.thrust_unit, log.thrust_in_newtons) == ("normalised", False)
    text = "".join(
        f'[[thrusters]]\ntopic = "/RCOU"\nfield = "C{k}"\nthruster = {k}\nstamp = "log_time"\n' for k in range(1, 5)
    )
    raw = open_log(BIN, parse_map(text), cache=False)
    assert raw.thrust_unit == "pwm_us" and thrust_label(raw.thrust_unit) == "thrust command (PWM, µs)"
    r = DFReader.DFReader_binary(str(BIN))
    first = r.recv_match(type="RCOU")
    assert raw.thrusters["t1_n"].iloc[0] == pytest.approx(float(first.C1))


def test_a_unit_the_map_cannot_have_is_refused_in_one_line():
    with pytest.raises(TopicMapError, match=r"unit applies to \[\[thrusters\]\] and is one of N, normalised"):
        parse_map('[[thrusters]]\ntopic = "/t"\nfield = "data"\nunit = "kgf"\n')
    with pytest.raises(TopicMapError, match="unit applies to"):
        parse_map('[heading]\ntopic = "/h"\nunit = "N"\n')
    two = '[[thrusters]]\ntopic = "/a"\nfield = "data"\nunit = "N"\n[[thrusters]]\ntopic = "/b"\nfield = "data"\n'
    with pytest.raises(TopicMapError, match=r"name different units \(N, pwm_us\)"):
        parse_map(two + 'unit = "pwm_us"\n')
    assert set(THRUST_UNITS) == {"N", "normalised", "pwm_us", "unknown"}
