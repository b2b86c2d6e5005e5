"""ROS 1 bags pass Debian's own ROS tools (python3-rosbag): ``rosbag info`` and ``rosbag.Bag``.

Those tools run on the system Python (/usr/bin/python3), outside the venv, and
know nothing of uuv_msgs: they build the message classes from the definitions
in the bag (genpy), computing each md5 themselves (genmsg).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
import yaml

from tests.logs.writer_samples import assert_same, many_records, sample_records, to_message
from uuvlab.logs.contract import LATCHED_TOPICS, TOPIC_TYPES, Record
from uuvlab.logs.writers import COMPRESSIONS, write_log

ROSBAG = "/usr/bin/rosbag"
SYSTEM_PYTHON = "/usr/bin/python3"

pytestmark = pytest.mark.ros


def _have_tools() -> bool:
    if not Path(ROSBAG).exists() or not Path(SYSTEM_PYTHON).exists():
        return False
    probe = subprocess.run([SYSTEM_PYTHON, "-c", "import rosbag, roslz4"], capture_output=True, timeout=60)
    return probe.returncode == 0


@pytest.fixture(scope="module")
def ros_tools() -> None:
    if _have_tools():
        return
    reason = f"Debian's python3-rosbag ({ROSBAG}, rosbag and roslz4 for {SYSTEM_PYTHON}) is not installed"
    if os.environ.get("CI"):
        pytest.fail(f"{reason}; scripts/system-packages.txt lists it, so CI must have it")
    pytest.skip(f"{reason}: `make setup` installs it")


# Runs under the system Python: reads every message with rosbag.Bag and prints JSON, floats as hex.
READER = r"""
import json, sys
import genpy, rosbag

def plain(v):
    if isinstance(v, float):
        return {"f": v.hex()}
    if isinstance(v, genpy.TVal):
        return {"secs": v.secs, "nsecs": v.nsecs}
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    if hasattr(v, "__slots__") and hasattr(v, "_type"):
        return {k: plain(getattr(v, k)) for k in v.__slots__}
    return v

out = {"messages": [], "connections": []}
with rosbag.Bag(sys.argv[1]) as bag:
    for topic, msg, t in bag.read_messages():
        out["messages"].append([topic, t.to_nsec(), type(msg)._md5sum, plain(msg)])
    for c in bag._connections.values():
        out["connections"].append({"topic": c.topic, "type": c.datatype, "md5": c.md5sum,
                                   "latching": c.header.get("latching", b"").decode()})
json.dump(out, sys.stdout)
"""


def _namespace(v: Any) -> Any:
    """JSON from READER -> attribute objects with real floats, as to_message expects."""
    if isinstance(v, dict):
        if set(v) == {"f"}:
            return float.fromhex(v["f"])
        return SimpleNamespace(**{k: _namespace(x) for k, x in v.items()})
    if isinstance(v, list):
        return [_namespace(x) for x in v]
    return v


def read_with_rosbag(path: Path) -> dict:
    proc = subprocess.run([SYSTEM_PYTHON, "-c", READER, str(path)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "WARNING" not in proc.stderr, proc.stderr  # e.g. an md5 mismatch
    return json.loads(proc.stdout)


def rosbag_info(path: Path) -> dict:
    proc = subprocess.run([ROSBAG, "info", "--yaml", str(path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return yaml.safe_load(proc.stdout)


@pytest.mark.parametrize("compression", COMPRESSIONS["ros1"])
def test_rosbag_info_describes_the_bag(tmp_path, ros_tools, compression):
    records = sample_records()
    bag = write_log(records, tmp_path / "run.bag", "ros1", compression=compression)
    info = rosbag_info(bag)
    assert info["messages"] == len(records)
    assert info["compression"] == (compression or "none")
    assert info["start"] == pytest.approx(min(r.log_time_ns for r in records) / 1e9, abs=1e-6)
    assert info["end"] == pytest.approx(max(r.log_time_ns for r in records) / 1e9, abs=1e-6)
    topics = {t["topic"]: (t["type"], t["messages"]) for t in info["topics"]}
    counts = {topic: sum(r.topic == topic for r in records) for topic in TOPIC_TYPES}
    assert topics == {topic: (TOPIC_TYPES[topic].replace("/msg/", "/"), counts[topic]) for topic in TOPIC_TYPES}
    # The human form works too (it is what a person runs first).
    plain = subprocess.run([ROSBAG, "info", str(bag)], capture_output=True, text=True, timeout=120)
    assert plain.returncode == 0 and "uuv_msgs/HeadingPlan" in plain.stdout


@pytest.mark.parametrize("compression", COMPRESSIONS["ros1"])
def test_rosbag_bag_reads_every_message_bit_for_bit(tmp_path, ros_tools, compression):
    records = sample_records()
    bag = write_log(records, tmp_path / "run.bag", "ros1", compression=compression)
    out = read_with_rosbag(bag)
    decoded: list[Record] = []
    for topic, t_ns, _class_md5, msg in out["messages"]:
        decoded.append(Record(topic, t_ns, to_message(topic, _namespace(msg))))
    assert_same(decoded, records)
    conns = {c["topic"]: c for c in out["connections"]}
    assert set(conns) == set(TOPIC_TYPES)
    # genmsg's md5 of the embedded text (class_md5) equals the md5 the bag declares
    class_md5 = {topic: md5 for topic, _, md5, _ in out["messages"]}
    for topic, conn in conns.items():
        assert conn["md5"] == class_md5[topic], topic
        assert conn["type"] == TOPIC_TYPES[topic].replace("/msg/", "/")
        assert conn["latching"] == ("1" if topic in LATCHED_TOPICS else "0"), topic
    # sensor_msgs/Range's md5 is the one every ROS 1 installation has
    assert conns["/sonar/bow_right"]["md5"] == "c005c34273dc426c67a020a87bc24148"


def test_rosbag_reads_a_multi_chunk_lz4_bag(tmp_path, ros_tools):
    n = 3000
    bag = write_log(many_records(n), tmp_path / "long.bag", "ros1", compression="lz4")
    info = rosbag_info(bag)
    assert info["messages"] == 5 * n
    assert info["compression"] == "lz4"
    out = read_with_rosbag(bag)
    assert len(out["messages"]) == 5 * n
    first = _namespace(out["messages"][0][3])
    assert out["messages"][0][0] == "/sonar/bow_right" and first.range == 3.0


def test_rosbag_reads_an_empty_bag(tmp_path, ros_tools):
    bag = write_log([], tmp_path / "empty.bag", "ros1")
    assert read_with_rosbag(bag) == {"messages": [], "connections": []}
    proc = subprocess.run([ROSBAG, "info", str(bag)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


def test_system_tools_do_not_see_the_venv():
    # The check is only independent if the system Python cannot import uuvlab or rosbags.
    if not Path(SYSTEM_PYTHON).exists() or shutil.which("rosbag") is None:
        pytest.skip("no system ROS tools here: `make setup` installs them")
    proc = subprocess.run(
        [SYSTEM_PYTHON, "-c", "import rosbags"], capture_output=True, timeout=60, env={"PATH": "/usr/bin:/bin"}
    )
    assert proc.returncode != 0
