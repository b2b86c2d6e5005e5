"""The log library: content-addressed uploads, safe names, safe zips, datasets by reference, topic maps."""

from __future__ import annotations

import hashlib
import io
import zipfile
from pathlib import Path

import pytest

from uuvlab.logs import open_log, sha256_of
from uuvlab.logs.errors import TopicMapError, UnsafeArchiveError
from uuvlab.workspace import Workspace, WorkspaceError, safe_name

REPO = Path(__file__).resolve().parents[1]
CASE1 = REPO / "datasets" / "paper" / "case-1.bag"
ROS2 = REPO / "datasets" / "pool-campaign" / "07-dropout-burst"


def test_same_upload_twice_is_one_copy(tmp_path):
    ws = Workspace(tmp_path / "ws")
    data = CASE1.read_bytes()
    a = ws.add_upload("case-1.bag", data)
    b = ws.add_upload("renamed.bag", io.BytesIO(data))
    assert a.sha256 == b.sha256 == hashlib.sha256(data).hexdigest()
    assert b.name == "case-1.bag"  # the first upload's entry is kept
    assert [p.name for p in (tmp_path / "ws" / "logs").iterdir()] == [a.sha256]
    assert Path(a.path).read_bytes() == data
    assert [e.sha256 for e in Workspace(tmp_path / "ws").entries()] == [a.sha256]  # the index persists
    assert list((tmp_path / "ws" / "tmp").iterdir()) == []  # nothing half-written left behind


@pytest.mark.parametrize(
    "given, safe",
    [
        ("../../etc/passwd.bag", "passwd.bag"),
        ("C:\\Users\\x\\run 1.mcap", "run_1.mcap"),
        ("..hidden.db3", "hidden.db3"),
        ("a/b/../c.zip", "c.zip"),
    ],
)
def test_user_names_become_safe_base_names(given, safe):
    assert safe_name(given) == safe


@pytest.mark.parametrize("bad", ["", "..", "/", "notes.txt", "run.bag.exe"])
def test_unusable_names_are_refused(bad):
    with pytest.raises(WorkspaceError):
        safe_name(bad)


def test_hostile_name_stays_inside_the_workspace(tmp_path):
    ws = Workspace(tmp_path / "ws")
    e = ws.add_upload("../../../../tmp/evil.bag", CASE1.read_bytes())
    p = Path(e.path).resolve()
    assert (tmp_path / "ws").resolve() in p.parents and p.name == "evil.bag"


def test_upload_limit_and_empty_file(tmp_path):
    ws = Workspace(tmp_path / "ws", max_upload_bytes=1000)
    with pytest.raises(WorkspaceError, match="upload limit"):
        ws.add_upload("big.bag", CASE1.read_bytes())
    with pytest.raises(WorkspaceError, match="empty"):
        ws.add_upload("empty.bag", b"")
    assert ws.entries() == [] and list((tmp_path / "ws" / "logs").iterdir()) == []


def _zip(entries) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, data in entries:
            zf.writestr(name, data)
    return buf.getvalue()


def test_zip_of_a_ros2_bag_is_stored_extracted_and_reads_like_the_folder(tmp_path):
    ws = Workspace(tmp_path / "ws")
    data = _zip([(f"bag/{f.name}", f.read_bytes()) for f in sorted(ROS2.iterdir())])
    e = ws.add_upload("bag.zip", data)
    stored = Path(e.path)
    assert stored.is_dir() and sorted(p.name for p in stored.iterdir()) == sorted(p.name for p in ROS2.iterdir())
    assert e.sha256 == hashlib.sha256(data).hexdigest()
    a, b = open_log(stored, cache=False), open_log(ROS2, cache=False)
    assert a.heading.equals(b.heading) and a.meta.message_count == b.meta.message_count


@pytest.mark.parametrize("entry", ["../escape.bag", "/abs/escape.bag"])
def test_unsafe_zip_entries_are_refused_and_nothing_written(tmp_path, entry):
    ws = Workspace(tmp_path / "ws")
    with pytest.raises(UnsafeArchiveError):
        ws.add_upload("evil.zip", _zip([(entry, b"#ROSBAG V2.0\n")]))
    assert not (tmp_path / "escape.bag").exists() and not (tmp_path / "ws" / "escape.bag").exists()
    assert ws.entries() == [] and list((tmp_path / "ws" / "logs").iterdir()) == []


def test_datasets_registered_by_reference(tmp_path):
    ws = Workspace(tmp_path / "ws")
    entries = ws.preload(REPO / "datasets")
    assert all(e.source == "dataset" for e in entries)
    assert {Path(e.path) for e in entries} >= {CASE1.resolve(), ROS2.resolve()}
    assert list((tmp_path / "ws" / "logs").iterdir()) == []  # nothing copied
    again = ws.preload(REPO / "datasets")
    assert [e.sha256 for e in again] == [e.sha256 for e in entries]
    one = next(e for e in entries if Path(e.path) == CASE1.resolve())
    assert one.sha256 == sha256_of(CASE1)
    # uploading a dataset's bytes finds the dataset entry: still one copy
    assert ws.add_upload("copy.bag", CASE1.read_bytes()).source == "dataset"


def test_topic_maps_are_checked_saved_and_removed(tmp_path):
    ws = Workspace(tmp_path / "ws")
    e = ws.add_upload("case-1.bag", CASE1.read_bytes())
    log = open_log(e.path, cache=False)
    text = log.signal_map.to_toml()
    saved = ws.save_map(e.sha256, text)
    assert ws.map_path(e.sha256) == saved and saved.read_text() == text
    with pytest.raises(TopicMapError):
        ws.save_map(e.sha256, "[heading]\ntopic = ''\n")  # (a bare name is read as /NAME now)
    assert saved.read_text() == text  # a bad map never replaces a good one
    with pytest.raises(WorkspaceError):
        ws.map_path("../../etc")
    ws.remove(e.sha256)
    assert ws.entries() == [] and ws.map_path(e.sha256) is None and not Path(e.path).exists()
