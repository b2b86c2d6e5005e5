"""Hostile rosbag2 bags (issue 12: D1, D5, D6, D7, D8, the truncated .db3), built in tmp_path from the datasets.

Each case is a copy of a dataset bag with its metadata.yaml rewritten, its
.db3 altered with the sqlite3 module, or its MCAP storage changed at a record
found by walking the record structure. The asserted outcome is real: a
``LogError`` of one line naming the field or path, or a log with rows and
the issue that says what was skipped. Bombs and the shared reproducers run in
a bounded child (``bounded.open_bounded``: RLIMIT_AS 2 GiB, a timeout).
"""

from __future__ import annotations

import io
import math
import shutil
import sqlite3
import struct
import zlib
from pathlib import Path
from typing import Any

import pytest
from ruamel.yaml import YAML

from tests.logs.hostile.bounded import REPO, open_bounded
from tests.logs.hostile.test_zip import DB3_BAG, bomb, opened_under, read_meta
from uuvlab.logs import open_log
from uuvlab.logs.errors import LogCorruptError, LogError, LogFormatError

MCAP_BAG = REPO / "datasets" / "pool-campaign" / "02-case2-right"


def copy_bag(src: Path, dest: Path) -> Path:
    """A copy of a dataset bag folder (writable)."""
    shutil.copytree(src, dest)
    for p in dest.iterdir():
        p.chmod(0o644)
    return dest


def write_meta(bag: Path, doc: object) -> None:
    """Write ``doc`` as the bag's metadata.yaml."""
    buf = io.StringIO()
    YAML(typ="safe", pure=True).dump(doc, buf)
    (bag / "metadata.yaml").write_text(buf.getvalue())


def total_rows(log: Any) -> int:
    """All rows of a MissionLog's tables."""
    return sum(len(t) for t in log.tables.values())


def assert_one_line(err: BaseException, *needles: str) -> None:
    """The error is one line and names every needle."""
    text = str(err)
    assert "\n" not in text, text
    for n in needles:
        assert n in text, (n, text)


# --- D1: every path metadata.yaml names stays inside the bag's folder ---------------------------------


@pytest.fixture
def outside(tmp_path: Path) -> Path:
    """A real .db3 outside the bag (what an attacker would point at)."""
    d = tmp_path / "secret"
    d.mkdir()
    shutil.copy(DB3_BAG / "07-dropout-burst.db3", d / "x.db3")
    return d


@pytest.mark.parametrize("how", ["absolute", "dotdot", "symlink", "mixed"])
def test_d1_metadata_paths_outside_the_folder_are_refused_and_not_read(tmp_path, outside, how):
    bag = copy_bag(DB3_BAG, tmp_path / "bag")
    (bag / "07-dropout-burst.db3").unlink()  # only the outside file would give messages
    doc = read_meta(bag)
    named = {
        "absolute": [str(outside / "x.db3")],
        "dotdot": ["../secret/x.db3"],
        "symlink": ["link.db3"],
        "mixed": ["link.db3", "../secret/x.db3"],
    }[how]
    if how in ("symlink", "mixed"):
        (bag / "link.db3").symlink_to(outside / "x.db3")
    doc["rosbag2_bagfile_information"]["relative_file_paths"] = named
    write_meta(bag, doc)
    with pytest.raises(LogFormatError) as exc:
        open_log(bag, cache=False)
    assert_one_line(exc.value, "metadata.yaml", "relative_file_paths[0]", named[0])
    assert "absolute" in str(exc.value) or "outside" in str(exc.value)
    out, opened = opened_under(bag, outside)
    assert out.startswith("LogError") and opened == []


def test_d1_metadata_yaml_linking_outside_is_refused(tmp_path, outside):
    bag = copy_bag(DB3_BAG, tmp_path / "bag")
    shutil.move(bag / "metadata.yaml", outside / "metadata.yaml")
    (bag / "metadata.yaml").symlink_to(outside / "metadata.yaml")
    with pytest.raises(LogFormatError, match="link to outside"):
        open_log(bag, cache=False)


def test_d1_paths_inside_the_folder_still_read(tmp_path):
    # a name with a subfolder that resolves inside (old rosbag2 wrote the bag's name in front): read as before
    bag = copy_bag(DB3_BAG, tmp_path / "bag")
    doc = read_meta(bag)
    doc["rosbag2_bagfile_information"]["relative_file_paths"] = ["./sub/../07-dropout-burst.db3"]
    write_meta(bag, doc)
    assert total_rows(open_log(bag, cache=False)) == total_rows(open_log(DB3_BAG, cache=False))
    doc["rosbag2_bagfile_information"]["relative_file_paths"] = ["bag/07-dropout-burst.db3"]
    write_meta(bag, doc)
    log = open_log(bag, cache=False)
    assert "metadata" in [i.code for i in log.issues] and total_rows(log) > 0


# --- D5: a schema of the fields read -------------------------------------------------------------------


def _set_count(v: object):
    return lambda info: info["topics_with_message_count"][0].__setitem__("message_count", v)


def _set_tm(key: str, v: object):
    return lambda info: info["topics_with_message_count"][0]["topic_metadata"].__setitem__(key, v)


MISTYPED = {
    "count-text": (_set_count("many"), "topics_with_message_count[0].message_count is 'many'"),
    "count-inf": (_set_count(math.inf), "topics_with_message_count[0].message_count is inf"),
    "count-nan": (_set_count(math.nan), "topics_with_message_count[0].message_count is nan"),
    "count-negative": (_set_count(-1), "message_count is -1"),
    "count-huge": (_set_count(1 << 64), "message_count is 18446744073709551616"),
    "count-bool": (_set_count(True), "message_count is True"),
    "count-float": (_set_count(1.5), "message_count is 1.5"),
    "paths-int": (lambda i: i.__setitem__("relative_file_paths", 5), "relative_file_paths is 5"),
    "paths-text": (lambda i: i.__setitem__("relative_file_paths", "x.db3"), "relative_file_paths is 'x.db3'"),
    "paths-null-item": (lambda i: i.__setitem__("relative_file_paths", [None]), "relative_file_paths[0] is null"),
    "paths-nul-byte": (lambda i: i.__setitem__("relative_file_paths", ["a\x00b"]), "relative_file_paths[0]"),
    "paths-too-long": (lambda i: i.__setitem__("relative_file_paths", ["x" * 5000]), "relative_file_paths[0]"),
    "topics-null-item": (lambda i: i["topics_with_message_count"].insert(2, None), "topics_with_message_count[2]"),
    "topics-int": (lambda i: i.__setitem__("topics_with_message_count", 5), "topics_with_message_count is 5"),
    "topic-metadata-int": (
        lambda i: i["topics_with_message_count"][0].__setitem__("topic_metadata", 5),
        "topics_with_message_count[0].topic_metadata is 5",
    ),
    "name-int": (_set_tm("name", 5), "topic_metadata.name is 5"),
    "serialization-list": (_set_tm("serialization_format", ["cdr"]), "topic_metadata.serialization_format is a list"),
}


@pytest.mark.parametrize("case", sorted(MISTYPED))
def test_d5_mistyped_metadata_is_a_format_error_naming_the_field(tmp_path, case):
    change, needle = MISTYPED[case]
    bag = copy_bag(DB3_BAG, tmp_path / "bag")
    doc = read_meta(bag)
    change(doc["rosbag2_bagfile_information"])
    write_meta(bag, doc)
    with pytest.raises(LogFormatError) as exc:
        open_log(bag, cache=False)
    assert_one_line(exc.value, "metadata.yaml", needle)
    assert len(str(exc.value)) < 400


def test_d5_fields_not_read_are_not_checked(tmp_path):
    bag = copy_bag(DB3_BAG, tmp_path / "bag")
    doc = read_meta(bag)
    info = doc["rosbag2_bagfile_information"]
    info["duration"] = "whenever"
    info["custom_data"] = {"note": [1, "a*b &c", None]}
    info["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"] = 7
    write_meta(bag, doc)
    assert total_rows(open_log(bag, cache=False)) == total_rows(open_log(DB3_BAG, cache=False))


# --- D6: nesting, anchors and aliases refused before any object is built; size bounded -------------------


D6_TEXTS = {
    "deep-flow": ("rosbag2_bagfile_information: " + "[" * 50_000 + "]" * 50_000 + "\n", "nested deeper than 32"),
    "deep-block": (
        "rosbag2_bagfile_information:\n" + "".join(" " * (i + 2) + f"k{i}:\n" for i in range(2000)),
        "nested deeper than 32",
    ),
    "alias-bomb": (bomb(), "YAML anchor &a0"),
    "alias-bomb-16x16": (bomb(16, 16), "YAML anchor &a0"),
    "oversized": ("rosbag2_bagfile_information: {}\n# " + "x" * (5 << 20) + "\n", "larger than 4 MiB"),
    "not-utf8": ("rosbag2_bagfile_information: {}\n# \udcff\n", "not UTF-8"),
}


@pytest.mark.parametrize("case", sorted(D6_TEXTS))
def test_d6_yaml_bombs_are_refused_quickly_in_bounded_memory(tmp_path, case):
    text, needle = D6_TEXTS[case]
    bag = copy_bag(DB3_BAG, tmp_path / "bag")
    (bag / "metadata.yaml").write_bytes(text.encode("utf-8", "surrogateescape"))
    out = open_bounded(bag, timeout_s=60)
    assert out.log_error and "LogFormatError" in out.mro, (out.outcome, out.error, out.message, out.traceback[-800:])
    assert needle in out.message and "\n" not in out.message
    assert out.maxrss_mb < 600, out.maxrss_mb


def test_d6_an_alias_to_an_anchor_in_an_unread_field_is_refused_too(tmp_path):
    bag = copy_bag(DB3_BAG, tmp_path / "bag")
    text = (bag / "metadata.yaml").read_text().replace("custom_data: null", "custom_data: &c {a: 1}\n  x: *c")
    (bag / "metadata.yaml").write_text(text)
    with pytest.raises(LogFormatError, match="anchor &c at line"):
        open_log(bag, cache=False)


# --- D7: ros2 mcap storage, a message of a channel id no Channel record defines --------------------------


def _uncompressed_copy(src: Path, dest: Path) -> None:
    """``src`` (an MCAP file) rewritten with uncompressed chunks and CRCs, by the mcap package."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer

    with src.open("rb") as fi, dest.open("wb") as fo:
        reader = make_reader(fi)
        header = reader.get_header()
        w = Writer(fo, compression=CompressionType.NONE)
        w.start(profile=header.profile, library=header.library)
        schemas: dict[int, int] = {}
        chans: dict[int, int] = {}
        for schema, channel, msg in reader.iter_messages(log_time_order=False):
            if schema is not None and schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in chans:
                chans[channel.id] = w.register_channel(
                    channel.topic, channel.message_encoding, schemas.get(channel.schema_id, 0), channel.metadata
                )
            w.add_message(chans[channel.id], msg.log_time, msg.data, msg.publish_time, msg.sequence)
        w.finish()


def _retarget_a_message(path: Path, index: int) -> int:
    """Give the ``index``-th Message record of the first uncompressed chunk an unused channel id; returns it.

    Found by walking the records (opcode u8, length u64); the chunk CRC is recomputed.
    """
    buf = bytearray(path.read_bytes())
    pos, channel_ids, hit = 8, set(), None
    while pos + 9 <= len(buf):
        op, length = struct.unpack_from("<BQ", buf, pos)
        body = pos + 9
        if op == 0x06 and hit is None:  # Chunk: start, end, size u64 x3, crc u32, compression, records
            (clen,) = struct.unpack_from("<I", buf, body + 28)
            assert bytes(buf[body + 32 : body + 32 + clen]) == b"", "expected an uncompressed chunk"
            rstart = body + 32 + clen + 8
            (rlen,) = struct.unpack_from("<Q", buf, body + 32 + clen)
            p, seen = rstart, 0
            while p < rstart + rlen:
                iop, ilen = struct.unpack_from("<BQ", buf, p)
                if iop == 0x04:
                    channel_ids.add(struct.unpack_from("<H", buf, p + 9)[0])
                if iop == 0x05:
                    if seen == index:
                        hit = (p + 9, body + 24, rstart, rlen)
                    seen += 1
                p += 9 + ilen
        pos = body + length
        if op == 0x02:
            break
    assert hit is not None
    stray = max(channel_ids) + 100
    struct.pack_into("<H", buf, hit[0], stray)
    struct.pack_into("<I", buf, hit[1], zlib.crc32(buf[hit[2] : hit[2] + hit[3]]))
    path.write_bytes(bytes(buf))
    return stray


def test_d7_mcap_storage_message_of_an_unknown_channel_is_skipped_and_counted(tmp_path):
    bag = copy_bag(MCAP_BAG, tmp_path / "bag")
    mcap = bag / "02-case2-right.mcap"
    _uncompressed_copy(MCAP_BAG / mcap.name, mcap)
    intact = open_log(bag, cache=False)
    stray = _retarget_a_message(mcap, 40)
    out = open_bounded(bag)
    assert out.outcome == "ok", (out.error, out.message, out.traceback[-800:])
    found = [i for i in out.issues if i[0] == "unknown-connection"]
    assert found and f"channel id(s) {stray}" in found[0][1] and found[0][1].startswith("1 message")
    assert out.message_count == intact.meta.message_count - 1
    assert sum(out.rows.values()) >= total_rows(intact) - 1


# --- D8: sqlite3 values of the wrong type are damage ------------------------------------------------------


def _loosen(con: sqlite3.Connection, table: str) -> None:
    """Rebuild ``table`` without its constraints (NOT NULL, INTEGER PRIMARY KEY): any value can go in."""
    con.execute(f"CREATE TABLE loose AS SELECT * FROM {table}")
    con.execute(f"DROP TABLE {table}")
    con.execute(f"ALTER TABLE loose RENAME TO {table}")


def _damaged_db3(tmp_path: Path, *sql: str, loosen: str = "messages") -> Path:
    bag = copy_bag(DB3_BAG, tmp_path / "bag")
    con = sqlite3.connect(bag / "07-dropout-burst.db3")
    _loosen(con, loosen)
    for q in sql:
        con.execute(q)
    con.commit()
    con.close()
    return bag


FIRST = "(SELECT min(id) FROM messages)"
D8_ROWS = {
    "data-integer": f"UPDATE messages SET data = 5 WHERE id = {FIRST}",
    "data-null": f"UPDATE messages SET data = NULL WHERE id = {FIRST}",
    "data-text": f"UPDATE messages SET data = 'abc' WHERE id = {FIRST}",
    "timestamp-text": f"UPDATE messages SET timestamp = 'abc' WHERE id = {FIRST}",
    "timestamp-null": f"UPDATE messages SET timestamp = NULL WHERE id = {FIRST}",
    "timestamp-real": f"UPDATE messages SET timestamp = 1.5 WHERE id = {FIRST}",
}


@pytest.mark.parametrize("case", sorted(D8_ROWS))
def test_d8_message_rows_of_the_wrong_type_are_skipped_and_counted(tmp_path, case):
    bag = _damaged_db3(tmp_path, D8_ROWS[case])
    log = open_log(bag, cache=False)
    found = [i for i in log.issues if i.code == "damaged-rows"]
    assert found and "holds 1 messages" in found[0].message
    assert log.meta.message_count == open_log(DB3_BAG, cache=False).meta.message_count - 1


def test_d8_no_readable_row_is_a_corrupt_error(tmp_path):
    bag = _damaged_db3(tmp_path, "UPDATE messages SET data = NULL")
    with pytest.raises(LogCorruptError) as exc:
        open_log(bag, cache=False)
    assert_one_line(exc.value, "no message could be read")


D8_TOPICS = {
    "name-null": "UPDATE topics SET name = NULL WHERE name = '/compass/heading'",
    "type-null": "UPDATE topics SET type = NULL WHERE name = '/compass/heading'",
    "type-blob": "UPDATE topics SET type = x'ff00' WHERE name = '/compass/heading'",
    "id-text": "UPDATE topics SET id = 'x' || id WHERE name = '/compass/heading'",
}


@pytest.mark.parametrize("case", sorted(D8_TOPICS))
def test_d8_topic_rows_of_the_wrong_type_lose_that_topic_only(tmp_path, case):
    bag = _damaged_db3(tmp_path, D8_TOPICS[case], loosen="topics")
    log = open_log(bag, cache=False)
    codes = [i.code for i in log.issues]
    assert "damaged-topic" in codes and "unknown-topic-id" in codes
    assert log.heading.empty and len(log.tables["thrusters"]) > 0
    assert "/compass/heading" not in {t.name for t in log.meta.topics}


def test_d8_text_topic_id_in_messages_is_an_unknown_topic(tmp_path):
    bag = _damaged_db3(tmp_path, f"UPDATE messages SET topic_id = 'abc' WHERE id = {FIRST}")
    log = open_log(bag, cache=False)
    assert "unknown-topic-id" in [i.code for i in log.issues]


def test_d8_damaged_schema_text_is_read_past_with_an_issue(tmp_path):
    # the R07 damage, found by structure: a space of the index's CREATE statement in the file made 0xdf
    bag = copy_bag(DB3_BAG, tmp_path / "bag")
    db = bag / "07-dropout-burst.db3"
    with sqlite3.connect(f"file:{DB3_BAG / db.name}?mode=ro&immutable=1", uri=True) as con:
        (sql,) = con.execute("SELECT sql FROM sqlite_master WHERE type = 'index'").fetchone()
    data = bytearray(db.read_bytes())
    at = data.find(sql.encode())
    assert at > 0
    data[at + sql.index(" ")] = 0xDF
    db.write_bytes(bytes(data))
    log = open_log(bag, cache=False)
    assert [i for i in log.issues if i.code == "salvaged" and "malformed" in i.message]
    assert total_rows(log) == total_rows(open_log(DB3_BAG, cache=False))


def test_truncated_db3_keeps_the_messages_of_its_intact_pages(tmp_path):
    data = (DB3_BAG / "07-dropout-burst.db3").read_bytes()
    page = 4096
    kept = []
    for frac in (0.25, 0.5, 0.75, 0.95):
        cut = (int(len(data) * frac) // page) * page + page // 3  # a cut inside a page
        p = tmp_path / f"cut-{frac}.db3"
        p.write_bytes(data[:cut])
        log = open_log(p, cache=False)
        assert "salvaged" in [i.code for i in log.issues]
        kept.append(total_rows(log))
    assert kept == sorted(kept) and kept[0] > 0
    assert kept[-1] < total_rows(open_log(DB3_BAG / "07-dropout-burst.db3", cache=False))
    p = tmp_path / "cut-head.db3"
    p.write_bytes(data[: page * 2])
    with pytest.raises(LogError):
        open_log(p, cache=False)
