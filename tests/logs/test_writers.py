"""write_log: every format read back by other tools, bit for bit; no overwrite, no half-written output."""

from __future__ import annotations

import os
import sqlite3
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from tests.logs.writer_samples import (
    T0,
    assert_same,
    bits,
    expected,
    many_records,
    ros1_file_order,
    sample_records,
    to_message,
)
from uuvlab.errors import UuvlabError
from uuvlab.logs.contract import (
    COMPASS_TOPIC,
    CONFIG_TOPIC,
    LATCHED_TOPICS,
    TARGET_TOPIC,
    TOPIC_TYPES,
    HeadingReading,
    RangeReading,
    Record,
)
from uuvlab.logs.errors import LogError, LogWriteError, OutputExistsError
from uuvlab.logs.writers import COMPRESSIONS, FORMATS, write_log

BAG_FORMATS = ("ros1", "ros2-mcap", "ros2-sqlite3")  # the ones AnyReader opens
SUFFIX = {"ros1": ".bag", "ros2-mcap": "", "ros2-sqlite3": "", "mcap": ".mcap", "mcap-ros1": ".mcap"}


def out_path(tmp_path: Path, fmt: str, name: str = "run") -> Path:
    return tmp_path / f"{name}{SUFFIX[fmt]}"


def read_anyreader(path: Path) -> list[Record]:
    """All messages through rosbags' AnyReader, types only from the file (no default typestore)."""
    with AnyReader([path]) as reader:
        return [
            Record(conn.topic, log_time, to_message(conn.topic, reader.deserialize(raw, conn.msgtype)))
            for conn, log_time, raw in reader.messages()
        ]


def bag_combos():
    return [(fmt, c) for fmt in BAG_FORMATS for c in COMPRESSIONS[fmt]]


def test_stock_typestores_lack_uuv_msgs():
    # What makes the AnyReader tests meaningful: rosbags ships no uuv_msgs, so decoding them
    # proves the definitions were read from the file.
    for store in (Stores.ROS1_NOETIC, Stores.ROS2_HUMBLE, Stores.ROS2_JAZZY):
        assert not any(t.startswith("uuv_msgs/") for t in get_typestore(store).fielddefs)


@pytest.mark.parametrize("fmt,compression", bag_combos())
def test_anyreader_decodes_every_message_bit_for_bit(tmp_path, fmt, compression):
    records = sample_records()
    path = write_log(iter(records), out_path(tmp_path, fmt), fmt, compression=compression)
    assert path == out_path(tmp_path, fmt)
    assert_same(read_anyreader(path), records)
    with AnyReader([path]) as reader:  # the uuv_msgs types it decoded came from the file
        assert {t for t in reader.typestore.fielddefs if t.startswith("uuv_msgs/")} == {
            t for t in TOPIC_TYPES.values() if t.startswith("uuv_msgs/")
        }
    # nothing left beside the output
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]


@pytest.mark.parametrize("fmt", BAG_FORMATS)
def test_anyreader_types_carry_the_files_definitions(tmp_path, fmt):
    path = write_log(sample_records(), out_path(tmp_path, fmt), fmt)
    with AnyReader([path]) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert set(conns) == set(TOPIC_TYPES)
        for topic, conn in conns.items():
            assert conn.msgtype == TOPIC_TYPES[topic]
            assert conn.msgdef.data, f"{topic}: no definition stored"
        plan_fields = [name for name, _ in reader.typestore.fielddefs["uuv_msgs/msg/HeadingPlan"][1]]
        assert plan_fields == [
            "header",
            "heading_stamp_ns",
            "range_stamps_ns",
            "ranges_m",
            "alpha1_deg",
            "alpha2_deg",
            "alpha3_deg",
            "desired_heading_deg",
            "target_heading_deg",
            "lateral_offset_m",
            "status",
            "target_stamp_ns",
            "range_order",
        ]
        header_fields = [name for name, _ in reader.typestore.fielddefs["std_msgs/msg/Header"][1]]
        assert header_fields == (["seq", "stamp", "frame_id"] if fmt == "ros1" else ["stamp", "frame_id"])


def test_ros1_header_frames_and_seq(tmp_path):
    path = write_log(sample_records(), tmp_path / "a.bag", "ros1")
    seen = {}
    with AnyReader([path]) as reader:
        for conn, _, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == CONFIG_TOPIC:
                continue
            seen.setdefault(conn.topic, []).append((msg.header.seq, msg.header.frame_id))
            if conn.msgtype == "sensor_msgs/msg/Range":
                assert msg.radiation_type == 0  # ULTRASOUND
    for topic, items in seen.items():
        assert [s for s, _ in items] == list(range(len(items))), topic
    assert {f for _, f in seen["/sonar/stern_left"]} == {"stern_left"}
    assert {f for _, f in seen[COMPASS_TOPIC]} == {"base_link"}
    assert {f for _, f in seen[TARGET_TOPIC]} == {""}


def test_ros2_sqlite3_stores_definitions_and_hashes(tmp_path):
    path = write_log(sample_records(), tmp_path / "bag", "ros2-sqlite3")
    con = sqlite3.connect(f"file:{path / 'bag.db3'}?mode=ro", uri=True)
    try:
        (schema,) = con.execute("SELECT schema_version FROM schema").fetchone()
        defs = dict(con.execute("SELECT topic_type, encoding FROM message_definitions").fetchall())
        hashes = dict(con.execute("SELECT name, type_description_hash FROM topics").fetchall())
    finally:
        con.close()
    assert schema >= 4
    assert defs == dict.fromkeys(set(TOPIC_TYPES.values()), "ros2msg")
    assert all(h.startswith("RIHS01_") for h in hashes.values()) and set(hashes) == set(TOPIC_TYPES)
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "sqlite3"
    assert meta["message_count"] == len(sample_records())


@pytest.mark.parametrize("fmt", ["ros2-mcap", "ros2-sqlite3"])
def test_ros2_latched_topics_offer_transient_local(tmp_path, fmt):
    path = write_log(sample_records(), tmp_path / "bag", fmt)
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    for entry in meta["topics_with_message_count"]:
        topic = entry["topic_metadata"]["name"]
        profiles = entry["topic_metadata"]["offered_qos_profiles"]
        if isinstance(profiles, str):  # metadata version <= 8 keeps a YAML string
            profiles = yaml.safe_load(profiles)
        want = "transient_local" if topic in LATCHED_TOPICS else "volatile"
        assert [p["durability"] for p in profiles] == [want], topic
    with AnyReader([path]) as reader:
        for conn in reader.connections:
            durability = conn.ext.offered_qos_profiles[0].durability.name
            assert durability == ("TRANSIENT_LOCAL" if conn.topic in LATCHED_TOPICS else "VOLATILE")


def test_ros1_latched_connections(tmp_path):
    path = write_log(sample_records(), tmp_path / "a.bag", "ros1")
    with AnyReader([path]) as reader:
        latching = {c.topic: c.ext.latching for c in reader.connections}
    assert latching == {t: (1 if t in LATCHED_TOPICS else 0) for t in TOPIC_TYPES}


def test_log_time_ties_keep_the_given_order(tmp_path):
    # Records sharing a log time on three topics, given in an order that is neither
    # alphabetical nor the order their connections were created in.
    recs = [
        Record(COMPASS_TOPIC, T0, HeadingReading(T0, 1.0)),
        Record("/sonar/bow_right", T0, RangeReading(T0, "bow_right", 2.0, 0.2, 10.0)),
        Record(TARGET_TOPIC, T0 + 5, HeadingReading(T0, 9.0)),
        Record(TARGET_TOPIC, T0 + 10, HeadingReading(T0 + 1, 3.0)),
        Record("/sonar/bow_right", T0 + 10, RangeReading(T0 + 1, "bow_right", 4.0, 0.2, 10.0)),
        Record(COMPASS_TOPIC, T0 + 10, HeadingReading(T0 + 1, 5.0)),
    ]
    for fmt in ("ros2-mcap", "ros2-sqlite3"):
        path = write_log(recs, out_path(tmp_path, fmt, fmt), fmt)
        assert_same(read_anyreader(path), recs)
    # ROS 1: the bag stores them in the given order; index-based readers (rosbags,
    # rosbag.Bag) return ties by connection, so check the physical order.
    bag = write_log(recs, tmp_path / "ties.bag", "ros1")
    assert ros1_file_order(bag) == [(r.topic, r.log_time_ns) for r in recs]
    assert sorted(map(bits, read_anyreader(bag)), key=str) == sorted((bits(expected(r)) for r in recs), key=str)


@pytest.mark.parametrize("fmt", FORMATS)
def test_empty_input_gives_a_valid_empty_log(tmp_path, fmt):
    path = write_log([], out_path(tmp_path, fmt), fmt)
    assert path.exists()
    if fmt in BAG_FORMATS:
        with AnyReader([path]) as reader:
            assert reader.message_count == 0
            assert list(reader.messages()) == []
    else:
        from mcap.reader import make_reader

        with path.open("rb") as f:
            reader = make_reader(f, validate_crcs=True)
            assert reader.get_summary().statistics.message_count == 0
            assert list(reader.iter_messages()) == []


@pytest.mark.parametrize("fmt", ["ros1", "ros2-sqlite3", "mcap"])
def test_long_stream_crosses_chunks(tmp_path, fmt):
    # 3000 frames x 5 messages: well over rosbags' and mcap's 1 MiB chunks for ros1/mcap.
    n = 3000
    path = write_log(many_records(n), out_path(tmp_path, fmt), fmt)
    want = list(many_records(n))
    if fmt == "mcap":
        from mcap.reader import make_reader
        from mcap_ros2.decoder import DecoderFactory

        with path.open("rb") as f:
            reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
            assert len(reader.get_summary().chunk_indexes) >= 2
            got = [
                Record(ch.topic, m.log_time, to_message(ch.topic, d))
                for _, ch, m, d in reader.iter_decoded_messages(log_time_order=False)
            ]
    else:
        got = read_anyreader(path)
    assert_same(got, want)


# ---------------------------------------------------------------- errors


@pytest.mark.parametrize("fmt", FORMATS)
def test_existing_file_or_folder_is_never_overwritten(tmp_path, fmt):
    target = out_path(tmp_path, fmt)
    target.write_bytes(b"precious")
    with pytest.raises(OutputExistsError) as info:
        write_log(sample_records(), target, fmt)
    assert str(target) in str(info.value)
    assert target.read_bytes() == b"precious"
    folder = tmp_path / "existing"
    folder.mkdir()
    with pytest.raises(OutputExistsError):
        write_log(sample_records(), folder, fmt)
    assert list(folder.iterdir()) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([target.name, "existing"])


@pytest.mark.parametrize("fmt", FORMATS)
def test_unknown_topic_mid_stream_leaves_nothing(tmp_path, fmt):
    recs = sample_records()
    bad = recs[:10] + [Record("/sonar/fifth_probe", T0, HeadingReading(T0, 1.0))] + recs[10:]
    target = out_path(tmp_path, fmt)
    with pytest.raises(LogWriteError) as info:
        write_log(bad, target, fmt)
    msg = str(info.value)
    assert str(target) in msg and "record 10" in msg and "/sonar/fifth_probe" in msg
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("fmt", FORMATS)
def test_failing_input_iterator_leaves_nothing(tmp_path, fmt):
    def records() -> Iterator[Record]:
        yield from sample_records()[:7]
        raise RuntimeError("simulator crashed")

    with pytest.raises(RuntimeError, match="simulator crashed"):
        write_log(records(), out_path(tmp_path, fmt), fmt)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "record,problem",
    [
        (Record(COMPASS_TOPIC, T0, RangeReading(T0, "bow_right", 1.0, 0.2, 10.0)), "carries HeadingReading"),
        (Record("/sonar/bow_left", T0, RangeReading(T0, "bow_right", 1.0, 0.2, 10.0)), "probe 'bow_right'"),
        (Record(COMPASS_TOPIC, -1, HeadingReading(T0, 1.0)), "log time -1"),
        (Record(COMPASS_TOPIC, T0, HeadingReading(-5, 1.0)), "header stamp -5"),
        (Record(COMPASS_TOPIC, 1.5e18, HeadingReading(T0, 1.0)), "integer nanoseconds"),
        (Record(COMPASS_TOPIC, 2**31 * 1_000_000_000, HeadingReading(T0, 1.0)), "log time .* time range"),
        (("/compass/heading", T0, HeadingReading(T0, 1.0)), "expected a Record"),
    ],
)
@pytest.mark.parametrize("fmt", ["ros1", "ros2-sqlite3", "mcap-ros1"])
def test_bad_records_are_clear_errors(tmp_path, fmt, record, problem):
    target = out_path(tmp_path, fmt)
    with pytest.raises(LogWriteError, match=problem) as info:
        write_log(sample_records()[:3] + [record], target, fmt)
    assert isinstance(info.value, UuvlabError) and str(target) in str(info.value)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("fmt", FORMATS)
def test_stamps_up_to_2038_are_written_later_ones_refused(tmp_path, fmt):
    last = 2**31 * 1_000_000_000 - 1  # 2038-01-19T03:14:07.999999999: int32 seconds
    ok = Record(COMPASS_TOPIC, last, HeadingReading(last, 1.0))
    path = write_log([ok], out_path(tmp_path, fmt, "ok"), fmt)
    if fmt in BAG_FORMATS:
        assert_same(read_anyreader(path), [ok])
    too_late = Record(COMPASS_TOPIC, last, HeadingReading(last + 1, 1.0))
    with pytest.raises(LogWriteError, match="time range"):
        write_log([too_late], out_path(tmp_path, fmt, "late"), fmt)
    assert not out_path(tmp_path, fmt, "late").exists()


def test_format_compression_and_folder_errors(tmp_path):
    with pytest.raises(LogWriteError, match="unknown log format 'ros3'"):
        write_log([], tmp_path / "x", "ros3")
    with pytest.raises(LogWriteError, match="offers compression bz2, lz4"):
        write_log([], tmp_path / "x.bag", "ros1", compression="zstd")
    with pytest.raises(LogWriteError, match="not 'zstd'"):
        write_log([], tmp_path / "x", "ros2-sqlite3", compression="zstd")  # sqlite3 has no chunk compression
    with pytest.raises(LogWriteError, match="does not exist"):
        write_log([], tmp_path / "missing" / "x.bag", "ros1")
    assert list(tmp_path.iterdir()) == []


def test_errors_are_log_errors_naming_the_path(tmp_path):
    target = tmp_path / "x.mcap"
    target.write_text("")
    with pytest.raises(LogError) as info:
        write_log([], target, "mcap")
    assert info.value.path == target


def test_no_temp_left_beside_outputs_on_success(tmp_path):
    # The temporary folder is beside the target and gone afterwards, whatever the format.
    for fmt in FORMATS:
        write_log(sample_records(), out_path(tmp_path, fmt, fmt), fmt)
    leftovers = [p.name for p in tmp_path.iterdir() if ".partial-" in p.name]
    assert leftovers == []
    assert len(os.listdir(tmp_path)) == len(FORMATS)


@pytest.mark.parametrize("fmt", BAG_FORMATS)
def test_ranges_read_back_as_float32(tmp_path, fmt):
    # 3.1 m is stored as float32(3.1); beyond float32's range it is +inf (RangeReading rounds on
    # construction, so the record and the file agree).
    recs = [
        Record("/sonar/bow_left", T0, RangeReading(T0, "bow_left", 3.1, 0.2, 10.0)),
        Record("/sonar/bow_left", T0 + 1, RangeReading(T0 + 1, "bow_left", 1e39, 0.2, 10.0)),
    ]
    got = read_anyreader(write_log(recs, out_path(tmp_path, fmt), fmt))
    assert [r.message.range_m for r in got] == [3.0999999046325684, float("inf")]


@pytest.mark.parametrize("fmt", FORMATS)
def test_path_appearing_during_the_write_is_not_overwritten(tmp_path, fmt):
    target = out_path(tmp_path, fmt)

    def records() -> Iterator[Record]:
        recs = sample_records()
        yield from recs[:5]
        target.write_bytes(b"someone else's")  # another process takes the name meanwhile
        yield from recs[5:]

    with pytest.raises(OutputExistsError):
        write_log(records(), target, fmt)
    assert target.read_bytes() == b"someone else's"
    assert [p.name for p in tmp_path.iterdir()] == [target.name]
