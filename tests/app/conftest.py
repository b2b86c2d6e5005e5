"""Shared fixtures of the dashboard tests: a fresh workspace, the repo's datasets, the CLI's Table 6."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
APP = REPO / "app" / "streamlit_app.py"
DATASETS = REPO / "datasets"


@pytest.fixture
def workspace_env(tmp_path, monkeypatch):
    """A fresh, empty workspace folder for the app (datasets are preloaded from the repo)."""
    ws = tmp_path / "ws"
    monkeypatch.setenv("UUVLAB_WORKSPACE", str(ws))
    monkeypatch.setenv("UUVLAB_CACHE_DIR", str(tmp_path / "cache"))  # the log layer's cache, per test
    monkeypatch.delenv("UUVLAB_DATASETS", raising=False)
    return ws


def cli_table6(path: Path, tmp_path: Path) -> dict[str, str]:
    """max / mean / std as the ``uuvlab score`` command prints them for one file (run as a subprocess)."""
    db = tmp_path / f"cli-{path.name}.duckdb"
    out = subprocess.run(
        [sys.executable, "-m", "uuvlab.cli", "score", str(path), "--db", str(db), "--workers", "0", "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    ).stdout
    lines = out.splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("run "))
    row = lines[head + 2]
    # three decimals, or "-" where there is none (a run NOT EVALUATED has no Table 6)
    nums = re.findall(r"(?<=\s)(-?\d+\.\d{3}|-)(?=\s)", row)
    result = "NOT EVALUATED" if "NOT EVALUATED" in row else ("PASS" if "PASS" in row else "FAIL")
    return {"max": nums[0], "mean": nums[1], "std": nums[2], "result": result}
