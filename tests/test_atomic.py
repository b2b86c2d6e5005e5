"""uuvlab.atomic: results are written whole or not at all."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import pytest

from uuvlab.atomic import write_json_atomic, write_text_atomic


def test_writes_the_text_and_replaces_an_older_file(tmp_path: Path) -> None:
    target = tmp_path / "report.html"
    target.write_text("old")
    assert write_text_atomic(target, "new\r\nline") == target
    assert target.read_bytes() == b"new\r\nline"  # newlines kept as given
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html"]


def test_a_failed_rename_keeps_the_old_file_and_leaves_no_partial(tmp_path: Path, monkeypatch) -> None:
    target = tmp_path / "summary.json"
    target.write_text("before")

    def refuse(src: str, dst: str) -> None:
        raise OSError("disk gone")

    monkeypatch.setattr(os, "replace", refuse)
    with pytest.raises(OSError, match="disk gone"):
        write_json_atomic(target, {"a": 1})
    assert target.read_text() == "before"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]


def test_json_holds_what_json_cannot_as_strings(tmp_path: Path) -> None:
    out = write_json_atomic(tmp_path / "x.json", {"b": tmp_path, "a": 1.5})
    assert json.loads(out.read_text()) == {"a": 1.5, "b": str(tmp_path)}
    assert out.read_text().index('"a"') < out.read_text().index('"b"')  # sorted keys by default


def test_a_missing_folder_is_an_error_not_a_stray_file(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        write_text_atomic(tmp_path / "nope" / "x.txt", "x")
    assert list(tmp_path.iterdir()) == []


def test_a_written_file_gets_a_new_files_mode_not_mkstemps_0600(tmp_path: Path) -> None:
    # Results are read by others (CI collecting JUnit files, a web server showing a
    # report): the mode must be what open() would give under this umask.
    mask = os.umask(0o022)
    os.umask(mask)
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    written = write_text_atomic(tmp_path / "result.txt", "x")
    assert stat.S_IMODE(written.stat().st_mode) == stat.S_IMODE(plain.stat().st_mode) == 0o666 & ~mask
