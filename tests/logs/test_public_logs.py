"""Logs written by other tools (ros2/rosbag2, ros_comm, swri, inorbit, rosbags-rs, foxglove).

Counts and values below come from each folder's README / metadata (written
by the tools that recorded them), not from uuvlab.
"""

from __future__ import annotations

import pytest

from tests.logs.paths import DATA, public
from uuvlab.logs import open_log, open_raw
from uuvlab.logs.errors import LogError, LogFormatError, MissingTypeError

R2 = "ros2-rosbag2/rolling"


def codes(log):
    return {i.code for i in log.issues}


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
@pytest.mark.parametrize("name", ["talker", "convert_a", "convert_b"])
def test_qos_mismatch_folders_are_never_silently_empty(storage, name):
    # metadata.yaml's QoS differs from the storage's; rosbags' reader yields 0 messages here
    folder = public(f"{R2}/rosbag2_py/test/resources/{storage}/{name}")
    try:
        log = open_log(folder, cache=False)
    except MissingTypeError as err:  # sqlite3 convert_* use test_msgs without definitions
        assert "test_msgs" in str(err)
        return
    assert log.meta.message_count > 0
    assert "fewer-messages" not in codes(log)


def test_talker_counts_match_metadata():
    log = open_log(public(f"{R2}/rosbag2_py/test/resources/sqlite3/talker"), cache=False)
    counts = {t.name: t.count for t in log.meta.topics}
    assert counts["/topic"] == 10 and counts["/rosout"] == 10
    assert log.meta.format == "ros2-sqlite3"


@pytest.mark.parametrize("storage,fmt", [("sqlite3", "ros2-sqlite3"), ("mcap", "ros2-mcap")])
def test_split_bag_reads_every_file(storage, fmt):
    log = open_log(public(f"{R2}/rosbag2_py/test/resources/{storage}/wbag"), cache=False)
    assert log.meta.format == fmt
    assert log.meta.message_count == 6074  # metadata.yaml message_count
    assert "fewer-messages" not in codes(log)


def test_message_compressed_split_bag_without_metadata():
    folder = public("ros2-rosbag2/humble/rosbag2_tests/resources/reindex_test_bags/message_compression")
    log = open_log(folder, cache=False)
    assert "no-metadata" in codes(log)
    assert log.meta.message_count == 1127  # the count in target_metadata/message_compression/metadata.yaml


def test_file_compressed_split_bag_without_metadata():
    folder = public("ros2-rosbag2/humble/rosbag2_tests/resources/reindex_test_bags/file_compression")
    log = open_log(folder, cache=False)
    assert log.meta.message_count > 0 and "no-metadata" in codes(log)


@pytest.mark.parametrize(
    "rel",
    [
        "ros2-rosbag2/rolling/ros2bag/test/resources/empty_bag",
        "ros2-rosbag2/history-78b3711a/rosbag2_tests/resources/compressed_bag",
    ],
)
def test_empty_bags_open_with_a_no_messages_issue(rel):
    log = open_log(public(rel), cache=False)
    assert log.meta.message_count == 0
    assert "no-messages" in codes(log)
    assert log.heading.empty and list(log.heading.columns)[:4] == ["t_s", "stamp_ns", "log_time_ns", "seq"]


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_wrong_serialization_format_is_a_clear_error(storage):
    with pytest.raises(LogFormatError, match="wrong_format"):
        open_log(public(f"{R2}/rosbag2_tests/resources/{storage}/wrong_rmw_test"), cache=False)


def test_missing_test_msgs_definition_names_type_and_topic():
    with pytest.raises(MissingTypeError, match=r"test_msgs/msg/Strings.*/test_msg_strings"):
        open_log(public("ros2-rosbag2/history-9c377a85/rosbag2_tests/resources/test_msgs_string"), cache=False)


def test_metadata_naming_missing_files_is_a_clear_error():
    folder = public("ros2-rosbag2/humble/rosbag2_tests/resources/reindex_test_bags/target_metadata/multiple_files")
    with pytest.raises(LogFormatError, match="missing"):
        open_log(folder, cache=False)


def test_service_event_mcap_reads_its_topics():
    log = open_log(public(f"{R2}/rosbag2_tests/resources/mcap/bag_with_topics_and_service_events"), cache=False)
    assert log.meta.message_count == 10


def test_ros1_bags_of_other_tools():
    log = open_log(public("ros-ros_comm/tools/rosbag_storage/test/test.bag"), cache=False)
    assert log.meta.format == "ros1" and log.meta.message_count == 11
    for t in ("Float64", "Int32MultiArray", "PointCloud2"):
        log = open_log(public(f"bag-reader-java/src/test/resources/{t}.bag"), cache=False)
        assert log.meta.message_count == 1


def test_damaged_index_bag():
    log = open_log(public("rosbag-rs/dummy.bag"), cache=False)
    assert "no-messages" in codes(log)


def test_guessed_heading_from_a_magnetometer():
    log = open_log(public("inorbit-samples/inorbit_republisher/test/sample_data/fake_sensors_sample.bag"), cache=False)
    assert any("MagneticField" in g for g in log.signal_map.guessed)
    assert len(log.heading) == 10
    assert log.heading["heading_deg"].between(0, 360, inclusive="left").all()
    assert "target" in " ".join(log.signal_map.missing)


def test_raw_api_lists_connections():
    with open_raw(public("rosbags-rs/tests/test_bags/test_bag_mcap")) as raw:
        n = sum(1 for _ in raw.raw_messages())
        assert n == 188 and len(raw.connections) > 50


def test_committed_copies_open():
    # small public logs copied into tests/data (see tests/data/PROVENANCE.tsv)
    assert open_log(DATA / "public" / "test.bag", cache=False).meta.message_count == 11
    talker = open_log(DATA / "public" / "talker-sqlite3", cache=False)
    assert talker.meta.message_count == 20
    with pytest.raises(LogError):
        open_log(DATA / "public" / "wrong_rmw_test", cache=False)
