"""Every damaged input of the shared hostile set, through ``open_log`` and ``uuvlab inspect``.

The set (``tests/data/hostile``, its README maps each entry to a defect) was made
by hand from uuvlab's datasets; the per-defect tests build the same damage from the
datasets by structure. Here each reproducer is checked as a user would meet it: the
open gives a MissionLog or a ``LogError``, in bounded memory and time, and the CLI
says one line with exit 0 or 2, never a traceback.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.logs.paths import HOSTILE

from .bounded import cli_bounded, open_bounded


def _entries() -> list[Path]:
    out = []
    for entry in sorted(HOSTILE.iterdir()):
        if entry.name.startswith("README") or entry.name == "turn3":  # turn3: issue 26's, tested per H-number
            continue
        inner = list(entry.iterdir()) if entry.is_dir() else []
        # A folder with a metadata.yaml is a rosbag2 bag; a folder of one file stands for that file;
        # a folder holding one bag folder stands for that bag.
        if entry.is_dir() and not (entry / "metadata.yaml").exists():
            entry = inner[0] if len(inner) == 1 else entry
        out.append(entry)
    return out


ENTRIES = _entries()


@pytest.mark.parametrize("entry", ENTRIES, ids=[p.relative_to(HOSTILE).as_posix() for p in ENTRIES])
def test_open_log_gives_a_log_or_a_log_error_in_bounded_memory(entry: Path) -> None:
    got = open_bounded(entry, timeout_s=90)
    assert got.outcome in ("ok", "error"), f"{entry.name}: {got.outcome}: {got.message}"
    if got.outcome == "error":
        assert got.log_error, f"{entry.name}: {got.error} is not a LogError:\n{got.traceback}"
        assert str(entry.name) in got.message or str(entry) in got.message, got.message
    assert got.maxrss_mb < 1024, f"{entry.name}: {got.maxrss_mb:.0f} MB"


@pytest.mark.parametrize("entry", ENTRIES, ids=[p.relative_to(HOSTILE).as_posix() for p in ENTRIES])
def test_inspect_says_one_line_or_reports(entry: Path) -> None:
    done = cli_bounded(["inspect", str(entry)], timeout_s=90)
    assert done.returncode in (0, 2), f"exit {done.returncode}:\n{done.stderr[-3000:]}"
    assert "Traceback" not in done.stderr
    if done.returncode == 2:
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("uuvlab inspect: error: "), done.stderr
