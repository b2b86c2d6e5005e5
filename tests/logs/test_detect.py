"""Format detection by content: suffixes lie, magic bytes do not."""

from __future__ import annotations

import shutil

import pytest

from tests.logs.paths import DATA
from uuvlab.logs import open_log
from uuvlab.logs.detect import detect
from uuvlab.logs.errors import LogFormatError


@pytest.mark.parametrize(
    "src,kind,fmt",
    [
        ("test.bag", "ros1", "ros1"),
        ("talker-sqlite3/talker.db3", "sqlite3", "ros2-sqlite3"),
        ("wrong_rmw_test/wrong_rmw_test_0.mcap", "mcap", None),
    ],
)
def test_misnamed_files_are_read_by_content(tmp_path, src, kind, fmt):
    dst = tmp_path / "upload.log"
    shutil.copy2(DATA / "public" / src, dst)
    assert detect(dst) == kind
    if fmt:
        assert open_log(dst, cache=False).meta.format == fmt


def test_folder_kinds(tmp_path):
    assert detect(DATA / "public" / "talker-sqlite3") == "ros2-dir"
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(LogFormatError, match="without metadata.yaml"):
        detect(tmp_path)
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"\x89MCAP0\r\n" + b"\xff" * 40)
    with pytest.raises(LogFormatError, match="junk.mcap"):
        open_log(junk, cache=False)
