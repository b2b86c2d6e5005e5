"""Zipped logs: a good zip opens like its content; unsafe zips are refused and write nothing outside."""

from __future__ import annotations

import stat
import zipfile
from pathlib import Path

import pytest

from uuvlab.logs import open_log
from uuvlab.logs.errors import LogError, UnsafeArchiveError
from uuvlab.logs.safezip import extract_zip
from uuvlab.logs.writers import write_log
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario


@pytest.fixture(scope="module")
def run():
    return simulate(get_scenario("pool-case-3"), seed=2, duration_s=3.0)


def _tree(root: Path) -> set:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def test_zip_of_a_rosbag2_folder_opens_like_the_folder(run, tmp_path):
    bag = write_log(run.records, tmp_path / "bag", "ros2-mcap")
    z = tmp_path / "bag.zip"
    with zipfile.ZipFile(z, "w") as zf:
        for f in bag.iterdir():
            zf.write(f, f"bag/{f.name}")
    direct, zipped = open_log(bag, cache=False), open_log(z, cache=False)
    assert zipped.meta.format == "zip:ros2-mcap"
    assert zipped.meta.path == str(z)
    assert zipped.heading.equals(direct.heading) and zipped.plan.equals(direct.plan)


def test_zip_of_a_bag_file_named_oddly_is_dispatched_by_content(run, tmp_path):
    bag = write_log(run.records, tmp_path / "run.bag", "ros1")
    z = tmp_path / "upload.dat"  # no .zip suffix: the magic bytes decide
    with zipfile.ZipFile(z, "w") as zf:
        zf.write(bag, "run.bag")
    assert open_log(z, cache=False).meta.format == "zip:ros1"


def _evil(tmp_path: Path, kind: str) -> Path:
    z = tmp_path / f"{kind}.zip"
    with zipfile.ZipFile(z, "w") as zf:
        if kind == "dotdot":
            zf.writestr("ok/metadata.yaml", "x")
            zf.writestr("../escaped.txt", "gotcha")
        elif kind == "absolute":
            info = zipfile.ZipInfo("/tmp/uuvlab-absolute-escape.txt")
            zf.writestr(info, "gotcha")
        elif kind == "symlink":
            info = zipfile.ZipInfo("link")
            info.external_attr = (stat.S_IFLNK | 0o777) << 16
            zf.writestr(info, "/etc/passwd")
        elif kind == "many":
            for i in range(10_000):
                zf.writestr(f"f{i}.txt", "")
    return z


@pytest.mark.timeout(60)
@pytest.mark.parametrize(
    "kind,match",
    [("dotdot", r"\.\."), ("absolute", "absolute"), ("symlink", "symbolic link"), ("many", "10000 entries")],
)
def test_unsafe_zip_is_refused_and_writes_nothing(tmp_path, kind, match):
    z = _evil(tmp_path, kind)
    target = tmp_path / "out"
    before = _tree(tmp_path)
    with pytest.raises(UnsafeArchiveError, match=match) as err:
        extract_zip(z, target)
    assert str(z) in str(err.value)
    assert _tree(tmp_path) == before  # not even the target folder
    assert not Path("/tmp/uuvlab-absolute-escape.txt").exists()
    with pytest.raises(LogError):
        open_log(z, cache=False)
    assert _tree(tmp_path) == before


def test_damaged_zip_is_a_log_error(tmp_path, run):
    bag = write_log(run.records, tmp_path / "run.bag", "ros1")
    z = tmp_path / "run.zip"
    with zipfile.ZipFile(z, "w") as zf:
        zf.write(bag, "run.bag")
    data = bytearray(z.read_bytes())
    z.write_bytes(bytes(data[: len(data) // 2]))
    with pytest.raises(LogError, match="run.zip"):
        open_log(z, cache=False)
