"""Issue 26 H5: no verb's output ever replaces an input, --force or not (``uuvlab.cliargs.OutputGuard``).

The property: for every verb with an output option, an output path equal to an input log,
a file inside an input ROS 2 bag folder (its metadata.yaml, its storage file, or a new file
there), or the results database is refused (exit 2, one line) before any work, and every
input's bytes are unchanged. Hypothesis draws the verb, the option, the log as given (a
bag file, a bag folder, a bag's storage file) and the target; derandomised, so every run
checks the same cases.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import stat
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.logs.paths import HOSTILE, REPO

BAG1 = HOSTILE / "turn3" / "check-toml-deep" / "run.bag"
BAG2 = REPO / "datasets" / "pool-campaign" / "02-case2-right"


@dataclass(frozen=True)
class Work:
    """The inputs every example may name: a ROS 1 bag, a ROS 2 bag folder, a results database."""

    root: Path

    @property
    def bag1(self) -> Path:
        return self.root / "in.bag"

    @property
    def bag2(self) -> Path:
        return self.root / "BAG2"

    @property
    def db(self) -> Path:
        return self.root / "s.duckdb"

    def digests(self) -> dict[str, str]:
        """sha256 of every file under the work folder (what must never change)."""
        return {
            str(p.relative_to(self.root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(self.root.rglob("*"))
            if p.is_file()
        }


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory) -> Work:
    from uuvlab.campaign.store import ResultStore

    w = Work(tmp_path_factory.mktemp("guard"))
    shutil.copy(BAG1, w.bag1)
    shutil.copytree(BAG2, w.bag2)
    with ResultStore(w.db):
        pass
    return w


#: (verb argv before the output option, output option, whether the verb takes --db); {log}, {db} filled in
VERBS: list[tuple[list[str], str, bool]] = [
    (["replay", "{log}"], "--json", False),
    (["check", "{log}"], "--json", False),
    (["check", "{log}"], "--junit", False),
    (["check", "{log}"], "--summary", False),
    (["resim", "{log}"], "--json", False),
    (["resim", "{log}"], "--out", False),
    (["resim", "{log}", "--sweep", "pid.kp=0.5,0.6", "--db", "{db}"], "--json", True),
    (["resim", "{log}", "--sweep", "pid.kp=0.5,0.6"], "--db", True),
    (["report", "{log}"], "--html", False),
    (["report", "{log}", "--html", "{root}/ok.html"], "--pdf", False),
    (["score", "{log}", "--workers", "0", "--db", "{db}"], "--csv", True),
    (["score", "{log}", "--workers", "0", "--db", "{db}"], "--html", True),
    (["score", "{log}", "--workers", "0"], "--db", True),
    (["score", "{log}", "--workers", "0", "--db", "{db}", "--force"], "--csv", True),
    (["score", "{log}", "--workers", "0", "--db", "{db}", "--force"], "--html", True),
    (["compare", "A", "B", "--db", "{db}"], "--csv", True),
    (["compare", "A", "B", "--db", "{db}", "--force"], "--csv", True),
]

#: the log as given -> the targets that are inputs of it
LOGS: dict[str, Callable[[Work], Path]] = {
    "bag1": lambda w: w.bag1,
    "bag2 folder": lambda w: w.bag2,
    "bag2 storage file": lambda w: w.bag2 / "02-case2-right.mcap",
}
TARGETS: dict[str, Callable[[Work], Path]] = {
    "the log": lambda w: w.bag1,
    "bag2 metadata.yaml": lambda w: w.bag2 / "metadata.yaml",
    "bag2 storage file": lambda w: w.bag2 / "02-case2-right.mcap",
    "a new file in bag2": lambda w: w.bag2 / "new.out",
    "the database": lambda w: w.db,
}


def _cases() -> st.SearchStrategy[tuple[int, str, str]]:
    def allowed(case: tuple[int, str, str]) -> bool:
        i, log, target = case
        verb, flag, takes_db = VERBS[i]
        if target == "the database":
            return takes_db and flag != "--db"  # the database as --db is no output over an input
        if verb[0] == "compare":
            return False  # compare reads no log: only the database is its input
        if target == "the log":
            return log == "bag1"
        return log != "bag1"

    return st.tuples(
        st.integers(0, len(VERBS) - 1), st.sampled_from(sorted(LOGS)), st.sampled_from(sorted(TARGETS))
    ).filter(allowed)


@pytest.mark.timeout(600)
@settings(derandomize=True, max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=_cases())
def test_an_output_that_is_an_input_is_refused_and_the_input_unchanged(work: Work, case, capsys) -> None:
    from uuvlab.cli import main

    i, log_kind, target_kind = case
    verb, flag, _ = VERBS[i]
    log, target = LOGS[log_kind](work), TARGETS[target_kind](work)
    before = work.digests()
    argv = [a.format(log=log, db=work.db, root=work.root) for a in verb] + [flag, str(target)]
    assert main(argv) == 2, argv
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "never replaces an input" in err, (argv, err)
    assert work.digests() == before, argv
    assert not (work.bag2 / "new.out").exists()


def test_a_hard_link_to_an_input_is_the_input(tmp_path: Path) -> None:
    from uuvlab.cliargs import OutputGuard
    from uuvlab.errors import OutputIsInputError

    log = tmp_path / "in.bag"
    shutil.copy(BAG1, log)
    os.link(log, tmp_path / "other-name.json")
    with pytest.raises(OutputIsInputError, match="is the input"):
        OutputGuard.of([log]).check("--json", tmp_path / "other-name.json")
    OutputGuard.of([log]).check("--json", tmp_path / "fine.json")  # any other file: no objection


def test_a_replaced_output_keeps_its_mode(tmp_path: Path) -> None:
    """Atomic writes (temporary file, rename) keep the mode of the file they replace (issue 26 H5)."""
    from uuvlab.atomic import NEW_FILE_MODE, write_text_atomic

    private = tmp_path / "private.csv"
    private.write_text("old")
    private.chmod(0o600)
    write_text_atomic(private, "new")
    assert stat.S_IMODE(private.stat().st_mode) == 0o600 and private.read_text() == "new"
    fresh = write_text_atomic(tmp_path / "fresh.csv", "x")
    assert stat.S_IMODE(fresh.stat().st_mode) == NEW_FILE_MODE
