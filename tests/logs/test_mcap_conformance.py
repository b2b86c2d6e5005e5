"""The foxglove MCAP conformance suite: every file's messages equal its expected JSON.

Each ``.json`` lists the records a streamed reader must emit, in file order;
the Message records (channel id, log time, data bytes) must be exactly the
ones ``open_raw`` yields, in the same order.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.logs.paths import PUBLIC
from uuvlab.logs import open_raw

SUITE = PUBLIC / "mcap-conformance" / "data"
FILES = sorted(SUITE.rglob("*.mcap")) if SUITE.is_dir() else []


def _expected(mcap: Path) -> list:
    doc = json.loads(mcap.with_suffix(".json").read_text())
    out = []
    for rec in doc["records"]:
        if rec["type"] != "Message":
            continue
        f = dict(rec["fields"])
        out.append((int(f["channel_id"]), int(f["log_time"]), bytes(int(b) for b in f["data"])))
    return out


def test_suite_is_all_there():
    assert len(FILES) == 416


@pytest.mark.timeout(120)
def test_every_conformance_file_reads_its_expected_messages():
    checked_with_messages = 0
    for mcap in FILES:
        want = _expected(mcap)
        with open_raw(mcap) as raw:
            got = [(m.cid, m.log_time_ns, m.data) for m in raw.raw_messages()]
            issues = list(raw.issues)
        assert got == want, mcap.name
        assert not [i for i in issues if i.code == "salvaged"], (mcap.name, issues)
        if want:
            checked_with_messages += 1
    # OneMessage, OneSchemalessMessage and TenMessages variants hold messages
    assert checked_with_messages == 74 + 154 + 154


def test_ten_messages_keep_file_order_and_duplicates():
    mcap = SUITE / "TenMessages" / "TenMessages.mcap"
    with open_raw(mcap) as raw:
        times = [m.log_time_ns for m in raw.raw_messages()]
    assert times == [0, 2, 1, 3, 3, 5, 4, 7, 8, 9]
