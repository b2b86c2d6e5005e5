"""The uuv_msgs .msg files (which ROS tooling reads) agree with the message dataclasses
(``uuvlab.onboard.messages``, the one source the node, the writers and the tables derive from)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from uuvlab.logs import columns
from uuvlab.logs.contract import TOPIC_TYPES, Record
from uuvlab.logs.types import MSG_DIR, typestore
from uuvlab.logs.writers.convert import Encoder
from uuvlab.onboard.messages import UUV_MSGS, msg_fields, payload_fields


def _declared(text: str) -> list[tuple[str, str]]:
    """(type, name) of each field a .msg declares (comments and blank lines skipped; no constants here)."""
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            typ, name = line.split()
            out.append((typ, name))
    return out


def test_every_msg_file_has_a_dataclass_and_every_dataclass_a_file():
    assert sorted(p.stem for p in MSG_DIR.glob("*.msg")) == sorted(UUV_MSGS)


@pytest.mark.parametrize("name", sorted(UUV_MSGS))
def test_msg_file_agrees_with_the_dataclass_field_by_field(name):
    declared = _declared((MSG_DIR / f"{name}.msg").read_text(encoding="utf-8"))
    assert declared == msg_fields(UUV_MSGS[name])


@pytest.mark.parametrize("name", sorted(UUV_MSGS))
def test_the_typestore_reads_the_files_as_the_dataclass_has_them(name):
    # what rosbags parsed from the file: the field names after the header, in order
    fields = typestore("ros2").fielddefs[f"uuv_msgs/msg/{name}"][1]
    assert [f[0] for f in fields] == ["header", *payload_fields(UUV_MSGS[name])]


def test_every_payload_field_of_a_table_message_becomes_columns():
    for table, cls in columns.MESSAGE_TABLES.items():
        cols = columns.TABLES[table]
        for field in payload_fields(cls):
            assert set(columns.SPLIT.get(field, (field,))) <= set(cols), (table, field)


def _sample(cls: type) -> object:
    """A dataclass instance with a distinct value per field, of the field's .msg type."""
    values: dict[str, object] = {}
    for k, (typ, name) in enumerate(msg_fields(cls)):
        base, _, size = typ.partition("[")
        one = {"int64": 1000 + k, "float64": k + 0.25, "bool": k % 2 == 1, "string": f"s{k}"}.get(base)
        if name == "header":
            values["stamp_ns"] = 1_000_000_000 + k
        elif size:
            values[name] = tuple(one + j for j in range(int(size[:-1])))
        else:
            values[name] = one
    return cls(**values)


@pytest.mark.parametrize("flavour", ["ros1", "ros2"])
@pytest.mark.parametrize("name", sorted(UUV_MSGS))
def test_a_message_written_from_its_dataclass_reads_back_field_by_field(tmp_path, flavour, name):
    cls = UUV_MSGS[name]
    value = _sample(cls)
    msgtype = f"uuv_msgs/msg/{name}"
    topic = next(t for t, typ in TOPIC_TYPES.items() if typ == msgtype)
    store = typestore(flavour)
    enc = Encoder(store, flavour, tmp_path / "x").encode(0, Record(topic, 5, value))
    msg = store.deserialize_ros1(enc.data, msgtype) if flavour == "ros1" else store.deserialize_cdr(enc.data, msgtype)
    assert msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec == value.stamp_ns
    for field in dataclasses.fields(cls):
        if field.name == "stamp_ns":
            continue
        got, want = getattr(msg, field.name), getattr(value, field.name)
        if isinstance(want, tuple):
            assert np.array_equal(got, np.array(want))
        elif isinstance(want, float):
            assert got == want or (math.isnan(got) and math.isnan(want))
        else:
            assert got == want
