"""Plain MCAP output ("mcap", "mcap-ros1") and the rosbag2 mcap storage, through mcap's own reader."""

from __future__ import annotations

import collections
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap.records import Chunk, DataEnd, Footer
from mcap.stream_reader import CRCValidationError, StreamReader
from mcap_ros1.decoder import DecoderFactory as Ros1DecoderFactory
from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from tests.logs.writer_samples import assert_same, sample_records, to_message
from uuvlab.logs.contract import LATCHED_TOPICS, TOPIC_TYPES, Record
from uuvlab.logs.writers import COMPRESSIONS, write_log

PROFILES = {"mcap": ("ros2", "ros2msg", "cdr"), "mcap-ros1": ("ros1", "ros1msg", "ros1")}


def decoders(profile: str):
    return [Ros1DecoderFactory() if profile == "ros1" else Ros2DecoderFactory()]


def read_mcap(path: Path, profile: str):
    """(records, summary, header) read with CRC validation, messages in file order."""
    with path.open("rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=decoders(profile))
        header = reader.get_header()
        summary = reader.get_summary()
        records = [
            Record(channel.topic, message.log_time, to_message(channel.topic, decoded))
            for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False)
        ]
    return records, summary, header


@pytest.mark.parametrize("fmt,compression", [(f, c) for f in PROFILES for c in COMPRESSIONS[f]])
def test_plain_mcap_reads_back_with_crcs_and_matching_statistics(tmp_path, fmt, compression):
    profile, schema_encoding, message_encoding = PROFILES[fmt]
    records = sample_records()
    path = write_log(records, tmp_path / "run.mcap", fmt, compression=compression)
    got, summary, header = read_mcap(path, profile)
    assert_same(got, records)
    assert header.profile == profile
    stats = summary.statistics
    assert stats.message_count == len(records)
    assert stats.message_start_time == min(r.log_time_ns for r in records)
    assert stats.message_end_time == max(r.log_time_ns for r in records)
    per_topic = collections.Counter(r.topic for r in records)
    assert {summary.channels[cid].topic: n for cid, n in stats.channel_message_counts.items()} == per_topic
    assert stats.channel_count == len(TOPIC_TYPES)
    assert stats.schema_count == len(set(TOPIC_TYPES.values()))
    assert stats.chunk_count == len(summary.chunk_indexes) >= 1
    want_compression = compression or ""
    assert {ci.compression for ci in summary.chunk_indexes} == {want_compression}
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        assert channel.message_encoding == message_encoding
        assert schema.encoding == schema_encoding
        want_name = TOPIC_TYPES[channel.topic]
        assert schema.name == (want_name.replace("/msg/", "/") if profile == "ros1" else want_name)


@pytest.mark.parametrize("fmt", PROFILES)
def test_plain_mcap_latching_metadata(tmp_path, fmt):
    path = write_log(sample_records(), tmp_path / "run.mcap", fmt)
    _, summary, _ = read_mcap(path, PROFILES[fmt][0])
    for channel in summary.channels.values():
        latched = channel.topic in LATCHED_TOPICS
        if fmt == "mcap-ros1":
            assert channel.metadata["latching"] == ("1" if latched else "0")
        else:
            profiles = yaml.safe_load(channel.metadata["offered_qos_profiles"])
            assert [p["durability"] for p in profiles] == ["transient_local" if latched else "volatile"]


@pytest.mark.parametrize("fmt", PROFILES)
def test_crcs_are_written_and_catch_corruption(tmp_path, fmt):
    path = write_log(sample_records(), tmp_path / "run.mcap", fmt)
    kinds = collections.defaultdict(list)
    with path.open("rb") as f:
        for record in StreamReader(f, emit_chunks=True, validate_crcs=True).records:
            kinds[type(record)].append(record)
    assert kinds[Chunk] and all(c.uncompressed_crc != 0 for c in kinds[Chunk])
    assert kinds[DataEnd][0].data_section_crc != 0
    assert kinds[Footer][0].summary_crc != 0
    # Flip one byte inside a known payload (the config JSON, uncompressed chunk): the reader must notice.
    raw = bytearray(path.read_bytes())
    at = raw.index(b'"software_version"')
    raw[at + 2] ^= 0x20
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(bytes(raw))
    with broken.open("rb") as f, pytest.raises(CRCValidationError):
        reader = make_reader(f, validate_crcs=True, decoder_factories=decoders(PROFILES[fmt][0]))
        for _ in reader.iter_decoded_messages():
            pass


@pytest.mark.parametrize("fmt", PROFILES)
def test_plain_mcap_decodes_with_rosbags_from_the_schemas(tmp_path, fmt):
    # A second, independent decoder: rosbags' deserializers built only from the schema records.
    profile = PROFILES[fmt][0]
    records = sample_records()
    path = write_log(records, tmp_path / "run.mcap", fmt)
    store = get_typestore(Stores.EMPTY)
    got = []
    with path.open("rb") as f:
        reader = make_reader(f, validate_crcs=True)
        for schema in reader.get_summary().schemas.values():
            name = schema.name if profile == "ros2" else schema.name.replace("/", "/msg/", 1)
            store.register(get_types_from_msg(schema.data.decode(), name))
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            name = schema.name if profile == "ros2" else schema.name.replace("/", "/msg/", 1)
            if profile == "ros2":
                msg = store.deserialize_cdr(message.data, name)
            else:
                msg = store.deserialize_ros1(message.data, name)
            got.append(Record(channel.topic, message.log_time, to_message(channel.topic, msg)))
    assert_same(got, records)


@pytest.mark.parametrize("compression", [None, "zstd"])
def test_rosbag2_mcap_storage_passes_the_mcap_reader(tmp_path, compression):
    records = sample_records()
    bag = write_log(records, tmp_path / "bag", "ros2-mcap", compression=compression)
    got, summary, header = read_mcap(bag / "bag.mcap", "ros2")
    assert header.profile == "ros2"
    assert_same(got, records)
    assert summary.statistics.message_count == len(records)
    assert sum(summary.statistics.channel_message_counts.values()) == len(records)
