"""``uuvlab inspect`` answered from a log's index (ROS 1 index, MCAP summary, rosbag2 metadata), no message read.

The figures the index report shows are checked against the full read of the
same log (``open_log``: every message counted), the "no message read" claim
by damaging the messages and not the index (the index report is unchanged;
``--verify`` finds the damage) and by what the process imported; a log
without an index is read as before.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from uuvlab.cli import main
from uuvlab.logs import open_log
from uuvlab.logs.summary import read_summary
from uuvlab.logs.writers import write_log
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario

REPO = Path(__file__).resolve().parents[2]
SUFFIX = {"ros1": ".bag", "mcap": ".mcap", "mcap-ros1": ".mcap", "ros2-mcap": "", "ros2-sqlite3": ""}


@pytest.fixture(scope="module")
def records():
    return simulate(get_scenario("pool-case-1"), seed=2, duration_s=3.0).records


@pytest.mark.parametrize("fmt", sorted(SUFFIX))
def test_index_figures_are_the_full_reads(fmt, records, tmp_path):
    path = write_log(records, tmp_path / f"run{SUFFIX[fmt]}", fmt)
    s = read_summary(path)
    assert s is not None and s.format == fmt
    log = open_log(path, cache=False)
    assert {(t.name, t.count) for t in s.topics} == {(t.name, t.count) for t in log.meta.topics}
    assert {(t.name, t.msgtype) for t in s.topics} == {(t.name, t.msgtype) for t in log.meta.topics}
    assert s.message_count == log.meta.message_count == len(records)
    assert (s.start_ns, s.end_ns) == (log.meta.start_ns, log.meta.end_ns)


def test_inspect_reads_no_message(records, tmp_path):
    """A bag whose messages are damaged but whose index is intact: the index report, exit 0, nothing decoded."""
    bag = write_log(records, tmp_path / "run.bag", "ros1")
    data = bytearray(bag.read_bytes())
    at = data.index(b"index_pos=") + len(b"index_pos=")
    index_pos = int.from_bytes(data[at : at + 8], "little")
    assert 4096 < index_pos < len(data)
    for at in range(4200, index_pos - 64, 997):  # every ~1 kB of the chunks, the index left as it is
        data[at] ^= 0x5A
    bag.write_bytes(bytes(data))
    code = (
        "import sys, json; from uuvlab.cli import main; rc = main(['inspect', sys.argv[1]]); "
        "print(json.dumps([rc] + [m in sys.modules for m in ('numpy', 'rosbags', 'uuvlab.logs.ingest.build')]))"
    )
    done = subprocess.run([sys.executable, "-c", code, str(bag)], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert done.returncode == 0, done.stderr
    out, last = done.stdout.rsplit("\n", 2)[0], done.stdout.strip().splitlines()[-1]
    assert json.loads(last) == [0, False, False, False]  # nothing that decodes a message was even imported
    assert "the bag's index only" in out and f"({len(records)} messages" in out
    verify = subprocess.run(
        [sys.executable, "-m", "uuvlab.cli", "inspect", str(bag), "--verify"],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=120,
    )
    assert "issues: none" not in verify.stdout + verify.stderr  # the messages are damaged: reading says so


def test_verify_reads_every_message(records, tmp_path, capsys):
    bag = write_log(records, tmp_path / "run.bag", "ros1")
    assert main(["inspect", str(bag), "--verify"]) == 0
    out = capsys.readouterr().out
    assert "index only" not in out and "signals:" in out and "issues: none" in out


def test_a_log_without_an_index_is_read(records, tmp_path, capsys):
    bag = write_log(records, tmp_path / "run.bag", "ros1")
    data = bytearray(bag.read_bytes())
    at = data.index(b"index_pos=") + len(b"index_pos=")
    data[at : at + 8] = bytes(8)  # index_pos 0: a recording that was never closed
    bag.write_bytes(bytes(data))
    assert read_summary(bag) is None
    assert main(["inspect", str(bag)]) == 0
    out = capsys.readouterr().out
    assert "index only" not in out and "signals:" in out and "unindexed" in out
