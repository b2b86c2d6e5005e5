"""A simulated run written by uuvlab's writers in every format opens into the same MissionLog.

The expected values come from the simulator's records (not from a reader):
float64 fields must come back bit for bit, float32 fields (sensor_msgs/Range)
as the float32 rounding of the recorded value.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from uuvlab.logs import columns, contract, open_log
from uuvlab.logs.writers import COMPRESSIONS, FORMATS, write_log
from uuvlab.onboard import PROBES
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario

CASES = [(fmt, comp) for fmt in FORMATS for comp in COMPRESSIONS[fmt]]


@pytest.fixture(scope="module")
def run():
    return simulate(get_scenario("pool-case-1"), seed=3, duration_s=8.0)


@pytest.fixture(scope="module")
def written(run, tmp_path_factory):
    d = tmp_path_factory.mktemp("formats")
    out = {}
    for fmt, comp in CASES:
        out[(fmt, comp)] = write_log(run.records, d / f"run-{fmt}-{comp}", fmt, compression=comp)
    return out


@pytest.fixture(scope="module")
def reference(written):
    return open_log(written[("ros1", None)], cache=False)


def _records(run, topic):
    return [r for r in run.records if r.topic == topic]


@pytest.mark.timeout(60)
@pytest.mark.parametrize("fmt,comp", CASES, ids=[f"{f}-{c}" for f, c in CASES])
def test_every_format_gives_the_same_tables(written, reference, fmt, comp):
    log = open_log(written[(fmt, comp)], cache=False)
    assert log.issues == []
    assert log.meta.message_count == reference.meta.message_count
    for name in columns.TABLES:
        got, want = getattr(log, name), getattr(reference, name)
        assert tuple(got.columns) == columns.TABLES[name]
        assert got.equals(want), (fmt, comp, name)
    assert log.config_json == reference.config_json
    assert log.meta.start_ns == reference.meta.start_ns


def test_values_equal_the_recorded_messages(run, reference):
    log = reference
    start = min(r.log_time_ns for r in run.records)
    assert log.meta.start_ns == start
    assert log.meta.end_ns == max(r.log_time_ns for r in run.records)

    comp = _records(run, contract.COMPASS_TOPIC)
    assert log.heading["heading_deg"].tolist() == [r.message.heading_deg for r in comp]
    assert log.heading["stamp_ns"].tolist() == [r.message.stamp_ns for r in comp]
    assert log.heading["log_time_ns"].tolist() == [r.log_time_ns for r in comp]
    assert np.array_equal(log.heading["t_s"].to_numpy(), (np.array([r.message.stamp_ns for r in comp]) - start) / 1e9)

    for probe in PROBES:
        recs = _records(run, contract.SONAR_TOPICS[probe])
        rows = log.ranges[log.ranges["probe"] == probe]
        want = np.array([r.message.range_m for r in recs], dtype=np.float32).astype(np.float64)
        assert np.array_equal(rows["range_m"].to_numpy(), want, equal_nan=True)
        assert rows["stamp_ns"].tolist() == [r.message.stamp_ns for r in recs]

    plans = _records(run, contract.PLAN_TOPIC)
    assert len(log.plan) == len(plans) > 0
    for _k, name in enumerate(("alpha1_deg", "alpha3_deg", "desired_heading_deg", "lateral_offset_m")):
        assert log.plan[name].tolist() == [getattr(r.message, name) for r in plans]
    assert log.plan["status"].tolist() == [r.message.status for r in plans]
    assert log.plan["bow_left_range_m"].tolist() == [r.message.ranges_m[2] for r in plans]
    assert log.plan["stern_right_stamp_ns"].tolist() == [r.message.range_stamps_ns[1] for r in plans]

    cmds = _records(run, contract.THRUSTER_TOPIC)
    assert log.thrusters["t3_n"].tolist() == [r.message.thrust_n[2] for r in cmds]
    assert log.thrusters["saturated"].tolist() == [r.message.saturated for r in cmds]
    ctl = _records(run, contract.CONTROL_TOPIC)
    assert log.control["yaw_moment_nm"].tolist() == [r.message.yaw_moment_nm for r in ctl]
    assert log.control["plan_stamp_ns"].tolist() == [r.message.plan_stamp_ns for r in ctl]

    cfg = _records(run, contract.CONFIG_TOPIC)
    assert log.config_json == cfg[-1].message.json
    assert log.software_version == json.loads(cfg[-1].message.json)["software_version"]
    assert log.controller_config() == run.config


def test_seq_is_the_log_time_order_over_all_topics(run, reference):
    # independent: rank of each record in a stable sort by log time
    order = sorted(range(len(run.records)), key=lambda i: run.records[i].log_time_ns)
    rank = {i: r for r, i in enumerate(order)}
    want = [rank[i] for i, r in enumerate(run.records) if r.topic == contract.COMPASS_TOPIC]
    assert reference.heading["seq"].tolist() == want
    allseq = np.concatenate([getattr(reference, n)["seq"].to_numpy() for n in ("heading", "plan", "control")])
    assert len(set(allseq.tolist())) == len(allseq)
    for name in columns.TABLES:
        s = getattr(reference, name)["seq"].to_numpy()
        assert np.all(np.diff(s) >= 0), name


def test_dtypes_follow_the_contract(reference):
    for name, cols in columns.TABLES.items():
        df = getattr(reference, name)
        for c in cols:
            kind = str(df[c].dtype)
            if c.endswith("_ns") or c == "seq":
                assert kind == "int64", (name, c)
            elif c in ("probe", "status", "range_order"):
                assert kind == "str", (name, c)
            elif c in ("saturated", "yaw_saturated"):
                assert kind == "bool", (name, c)
            else:
                assert kind == "float64", (name, c)


def test_bare_storage_file_of_a_rosbag2_folder_opens_too(written, reference):
    folder = written[("ros2-sqlite3", None)]
    db3 = sorted(folder.glob("*.db3"))
    assert len(db3) == 1
    log = open_log(db3[0], cache=False)
    assert log.meta.format == "ros2-sqlite3"
    assert log.heading.equals(reference.heading)
