"""The third-party test data is in the repository, whole: a bare clone tests what CI tests.

Every file that the public logs' manifest (and the conformance suite's SHA256SUMS) lists is in
``tests/data`` with its recorded sha256, every reproducer that the hostile set's README names is
there, and no test reads data from outside the repository (the workspace's ``../shared``).
Under ``CI=true`` the conftest hook turns a skip for missing data into a failure as well.
"""

from __future__ import annotations

import csv
import hashlib
import re
from pathlib import Path

import pytest

from tests.logs.paths import DATA, HOSTILE, PUBLIC, REPO


def _sha256(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def test_every_public_log_of_the_manifest_is_here_unchanged() -> None:
    with (PUBLIC / "MANIFEST.tsv").open(newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f, delimiter="\t"))
    assert len(rows) >= 130
    for row in rows:
        # ArduSub's two logs sit in tests/data/ardusub, beside the README the ArduSub tests cite
        where = DATA / "ardusub" if row["source_dir"] == "ardusub" else PUBLIC / row["source_dir"]
        p = where / (Path(row["path"]).name if row["source_dir"] == "ardusub" else row["path"])
        assert p.is_file(), p
        assert p.stat().st_size == int(row["bytes"]), p
        assert _sha256(p) == row["sha256"], p


def test_the_mcap_conformance_suite_is_here_unchanged() -> None:
    suite = PUBLIC / "mcap-conformance"
    lines = (suite / "SHA256SUMS").read_text(encoding="utf-8").split("\n")
    sums = [line.split(maxsplit=1) for line in lines if line.strip()]
    assert len(sums) >= 416
    for digest, name in sums:
        assert _sha256(suite / name.lstrip("*")) == digest, name


def test_every_hostile_reproducer_of_its_readme_is_here() -> None:
    readme = (HOSTILE / "README.md").read_text(encoding="utf-8")
    entries = re.findall(r"^\| (R\d+[a-z]?-[^ |]+) \|", readme, flags=re.M)
    assert len(entries) == 17
    for entry in entries:
        assert (HOSTILE / entry).exists(), entry


def test_the_third_round_reproducers_are_here_unchanged() -> None:
    """Issue 26's reproducers (tests/data/hostile/turn3): every file of its SHA256SUMS, with that digest."""
    turn3 = HOSTILE / "turn3"
    sums = [line.split(maxsplit=1) for line in (turn3 / "SHA256SUMS").read_text(encoding="utf-8").splitlines()]
    assert len(sums) == 25
    for digest, name in sums:
        assert _sha256(turn3 / name.strip()) == digest, name


def test_no_test_reads_data_from_beside_the_clone() -> None:
    beside = re.compile(r"""["']shared["']|\.\./shared""")
    offenders = [
        str(p.relative_to(REPO))
        for p in sorted((REPO / "tests").rglob("*.py"))
        if p.name != Path(__file__).name and beside.search(p.read_text(encoding="utf-8"))
    ]
    assert offenders == []


def test_under_ci_a_skip_for_a_missing_part_fails(tmp_path: Path) -> None:
    """The suite's conftest turns ``skip("... make setup ...")`` into a failure when CI=true, and only then."""
    import os
    import shutil
    import subprocess
    import sys

    shutil.copy(REPO / "tests" / "conftest.py", tmp_path / "conftest.py")
    (tmp_path / "test_parts.py").write_text(
        "import pytest\n"
        "def test_tool_missing():\n    pytest.skip('chromium missing: `make setup` installs it')\n"
        "def test_other_reason():\n    pytest.skip('no Python 3.8 interpreter on this machine')\n"
    )

    def run(ci: str) -> str:
        env = {**os.environ, "CI": ci, "PYTHONDONTWRITEBYTECODE": "1"}
        argv = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist", "-o", "addopts="]
        done = subprocess.run(
            argv + [str(tmp_path)], cwd=tmp_path, capture_output=True, text=True, env=env, timeout=120
        )
        return done.stdout.strip().splitlines()[-1]

    assert "1 failed, 1 skipped" in run("true")
    assert "2 skipped" in run("false")


def test_the_suite_reads_and_writes_a_log_cache_of_its_own(tmp_path_factory: pytest.TempPathFactory) -> None:
    # ~/.cache/uuvlab is shared by every checkout on the machine (another branch's entries).
    from uuvlab.logs.cache import cache_dir

    home = Path.home() / ".cache" / "uuvlab"
    here = cache_dir().resolve()
    assert here != home.resolve()
    assert here.is_relative_to(tmp_path_factory.getbasetemp().resolve())
