"""Findings about logs that still read: gaps, stamps, duplicates, counts, lost signals, msg_dirs."""

from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path

import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from tests.logs.paths import DATA
from uuvlab.logs import contract, open_log, parse_map
from uuvlab.logs.errors import MissingTypeError
from uuvlab.logs.writers import write_log
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario

S = 1_000_000_000


def _issues(log, code):
    return [i for i in log.issues if i.code == code]


def test_gap_duplicate_and_backward_stamps_are_reported(tmp_path):
    run = simulate(get_scenario("pool-case-1"), seed=2, duration_s=6.0)
    recs = list(run.records)
    t0 = recs[0].log_time_ns
    compass = [k for k, r in enumerate(recs) if r.topic == contract.COMPASS_TOPIC]
    # 1) a 1.5 s hole in the compass stream
    hole = {k for k in compass if t0 + 2 * S <= recs[k].log_time_ns < t0 + 3.5 * S}
    # 2) one compass message recorded twice
    dup = compass[10]
    # 3) two later compass readings whose stamps are swapped (the second goes backwards)
    a, b = compass[-20], compass[-19]
    ma, mb = recs[a].message, recs[b].message
    recs[a] = replace(recs[a], message=replace(ma, stamp_ns=mb.stamp_ns))
    recs[b] = replace(recs[b], message=replace(mb, stamp_ns=ma.stamp_ns))
    out = []
    for k, r in enumerate(recs):
        if k in hole:
            continue
        out.append(r)
        if k == dup:
            out.append(r)
    log = open_log(write_log(out, tmp_path / "odd.bag", "ros1"), cache=False)
    gap = _issues(log, "gap")
    assert [i.topic for i in gap] == [contract.COMPASS_TOPIC]
    assert "longest 1.5" in gap[0].message
    dups = _issues(log, "duplicate")
    assert [i.topic for i in dups] == [contract.COMPASS_TOPIC] and dups[0].message.startswith("1 ")
    back = _issues(log, "non-monotonic")
    assert [i.topic for i in back] == [contract.COMPASS_TOPIC] and back[0].message.startswith("1 ")


def test_fewer_messages_than_metadata_promises(tmp_path):
    bag = tmp_path / "talker"
    shutil.copytree(DATA / "public" / "talker-sqlite3", bag)
    meta = (bag / "metadata.yaml").read_text()
    # the storage holds 10 /topic messages; make the metadata promise 14
    assert meta.count("message_count: 10") == 2
    (bag / "metadata.yaml").write_text(meta.replace("message_count: 10", "message_count: 14", 1))
    log = open_log(bag, cache=False)
    few = _issues(log, "fewer-messages")
    assert len(few) == 1 and "read 10 of the 14" in few[0].message


def _strip_definitions(bag: Path) -> None:
    """Make a rosbags-written bag like the older ones that carry no message definitions."""
    import sqlite3

    for db in bag.glob("*.db3"):
        con = sqlite3.connect(db)
        con.execute("DELETE FROM message_definitions")
        con.commit()
        con.close()


ACME = "std_msgs/Header header\nfloat64 heading_deg\nfloat64 quality\n"


@pytest.fixture()
def acme_bag(tmp_path):
    """A rosbag2 sqlite3 bag without embedded definitions: a contract compass and a custom acme type."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg(ACME, "acme_msgs/msg/Bearing"))
    from uuvlab.logs.types import typestore as uuv_store

    ustore = uuv_store("ros2")
    path = tmp_path / "bag"
    with Writer(path, version=8, storage_plugin=StoragePlugin.SQLITE3) as w:
        c1 = w.add_connection(contract.COMPASS_TOPIC, "uuv_msgs/msg/Heading", typestore=ustore)
        c2 = w.add_connection("/acme/target", "acme_msgs/msg/Bearing", typestore=store)
        for i in range(4):
            t = 50 * S + i * S // 10
            stamp = store.types["builtin_interfaces/msg/Time"](sec=t // S, nanosec=t % S)
            hdr = store.types["std_msgs/msg/Header"](stamp=stamp, frame_id="")
            h = ustore.types["uuv_msgs/msg/Heading"](header=hdr, heading_deg=10.0 + i)
            w.write(c1, t, ustore.serialize_cdr(h, "uuv_msgs/msg/Heading"))
            b = store.types["acme_msgs/msg/Bearing"](header=hdr, heading_deg=200.0 + i, quality=0.5)
            w.write(c2, t + 1, store.serialize_cdr(b, "acme_msgs/msg/Bearing"))
    _strip_definitions(path)
    msgs = tmp_path / "msgs" / "acme_msgs" / "msg"
    msgs.mkdir(parents=True)
    (msgs / "Bearing.msg").write_text(ACME)
    return path, tmp_path / "msgs"


MAP = '[heading]\ntopic = "/compass/heading"\nfield = "heading_deg"\n[target]\ntopic = "/acme/target"\nfield = "heading_deg"\n'


def test_a_missing_type_loses_only_its_signal(acme_bag):
    path, _ = acme_bag
    log = open_log(path, parse_map(MAP), cache=False)
    assert log.heading["heading_deg"].tolist() == [10.0, 11.0, 12.0, 13.0]
    assert log.target.empty
    lost = _issues(log, "missing-type")
    assert len(lost) == 1 and lost[0].topic == "/acme/target"
    assert "acme_msgs/msg/Bearing" in lost[0].message and "target" in lost[0].message


def test_msg_dirs_supply_the_missing_definition(acme_bag):
    path, msgs = acme_bag
    log = open_log(path, parse_map(MAP), cache=False, msg_dirs=[msgs])
    assert log.target["heading_deg"].tolist() == [200.0, 201.0, 202.0, 203.0]
    assert not _issues(log, "missing-type")


def test_nothing_decodable_is_an_error_naming_type_and_topic(acme_bag, tmp_path):
    path, _ = acme_bag
    m = parse_map('[target]\ntopic = "/acme/target"\nfield = "heading_deg"\n')
    # with only the acme topic mapped, the compass still decodes: not an error
    assert open_log(path, m, cache=False).target.empty
    only = tmp_path / "only-acme"
    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg(ACME, "acme_msgs/msg/Bearing"))
    with Writer(only, version=8, storage_plugin=StoragePlugin.SQLITE3) as w:
        c = w.add_connection("/acme/target", "acme_msgs/msg/Bearing", typestore=store)
        stamp = store.types["builtin_interfaces/msg/Time"](sec=1, nanosec=0)
        hdr = store.types["std_msgs/msg/Header"](stamp=stamp, frame_id="")
        w.write(
            c,
            S,
            store.serialize_cdr(
                store.types["acme_msgs/msg/Bearing"](header=hdr, heading_deg=1.0, quality=1.0), "acme_msgs/msg/Bearing"
            ),
        )
    _strip_definitions(only)
    with pytest.raises(MissingTypeError, match=r"acme_msgs/msg/Bearing.*/acme/target"):
        open_log(only, cache=False)


def test_bad_recorded_controller_config_is_an_issue_not_a_crash(tmp_path):
    run = simulate(get_scenario("pool-case-1"), seed=2, duration_s=1.0)
    recs = [
        r
        if r.topic != contract.CONFIG_TOPIC
        else replace(r, message=contract.ConfigText('{"software_version": "9.9", "controller": {"pid": {"kp": -1}}}'))
        for r in run.records
    ]
    log = open_log(write_log(recs, tmp_path / "bad.mcap", "mcap"), cache=False)
    assert log.software_version == "9.9"
    assert log.controller_config() is None
    cfg = _issues(log, "config")
    assert len(cfg) == 1 and "pid.kp" in cfg[0].message


def test_messages_of_an_unknown_topic_id_are_reported(tmp_path):
    import sqlite3

    bag = tmp_path / "talker"
    shutil.copytree(DATA / "public" / "talker-sqlite3", bag)
    con = sqlite3.connect(bag / "talker.db3")
    con.execute("UPDATE messages SET topic_id = 99 WHERE id IN (SELECT id FROM messages ORDER BY id LIMIT 3)")
    con.commit()
    con.close()
    log = open_log(bag, cache=False)
    unknown = _issues(log, "unknown-topic-id")
    assert len(unknown) == 1 and "holds 3 messages" in unknown[0].message
    assert log.meta.message_count == 17
