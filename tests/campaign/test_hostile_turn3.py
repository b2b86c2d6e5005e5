"""Issue 26's reproducers of the campaign verbs (score, check, resim --sweep), one test per H-number.

Each runs the CLI in a bounded child (``cli_bounded``: ``RLIMIT_AS`` 2 GiB and a timeout, so a
read of /dev/zero or a billion-point grid fails the test, not the machine) on copies in
tmp_path of ``tests/data/hostile/turn3``: one line on stderr, exit 2 (or the documented 0/1),
never 3.
"""

from __future__ import annotations

import shutil
import sqlite3
from pathlib import Path

import pytest

from tests.logs.hostile.bounded import cli_bounded
from tests.logs.paths import HOSTILE

TURN3 = HOSTILE / "turn3"
RUN = TURN3 / "check-toml-deep" / "run.bag"


def _copy(name: str, tmp_path: Path) -> Path:
    dest = tmp_path / name
    shutil.copytree(TURN3 / name, dest)
    for p in [dest, *dest.rglob("*")]:
        p.chmod(0o755 if p.is_dir() else 0o644)
    return dest


def _one_line_exit_2(done, *words: str) -> None:
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert done.stderr.count("\n") == 1 and "internal error" not in done.stderr, done.stderr
    for w in words:
        assert w in done.stderr, done.stderr


@pytest.mark.timeout(300)
@pytest.mark.parametrize("name", ["campaign-topic-map-outside", "campaign-topic-map-dev-zero"])
def test_h1_a_campaign_names_no_file_outside_its_folder(tmp_path: Path, name: str) -> None:
    folder = _copy(name, tmp_path)
    done = cli_bounded(["score", str(folder), "--workers", "0", "--db", str(tmp_path / "s.duckdb")], timeout_s=200)
    _one_line_exit_2(done, "outside the folder")
    assert "root:" not in done.stderr and "line " not in done.stderr  # nothing of the file said


@pytest.mark.timeout(300)
def test_h1_a_symlink_out_of_the_campaign_is_outside_too(tmp_path: Path) -> None:
    folder = tmp_path / "camp"
    folder.mkdir()
    shutil.copy(RUN, folder / "run.bag")
    outside = tmp_path / "elsewhere.toml"
    outside.write_text("")
    (folder / "map.toml").symlink_to(outside)
    (folder / "campaign.toml").write_text('topic_map = "map.toml"\n')
    done = cli_bounded(["score", str(folder), "--workers", "0", "--db", str(tmp_path / "s.duckdb")], timeout_s=200)
    _one_line_exit_2(done, "outside the folder")


@pytest.mark.timeout(300)
@pytest.mark.parametrize(
    "argv",
    [
        ["inspect", "--topic-map", "/dev/zero", "{log}"],
        ["check", "{log}", "--baseline", "/dev/zero"],
        ["replay", "{log}", "--config", "/dev/zero"],
        ["score", "{log}", "--workers", "0", "--db", "{tmp}/s.duckdb", "--topic-map", "/dev/zero"],
        ["check", "{log}", "--baseline", "{big}"],
    ],
)
def test_h1_every_text_input_is_a_capped_regular_file(tmp_path: Path, argv: list[str]) -> None:
    log = tmp_path / "run.bag"
    shutil.copy(RUN, log)
    big = tmp_path / "big.json"
    with big.open("wb") as f:
        f.truncate(64 << 20)  # sparse: 64 MB of zeros, over every cap
    done = cli_bounded([a.format(log=log, tmp=tmp_path, big=big) for a in argv], timeout_s=200)
    _one_line_exit_2(done)
    assert "not a regular file" in done.stderr or "larger than" in done.stderr, done.stderr


@pytest.mark.timeout(300)
def test_h4_a_sqlite_file_as_db_is_refused_by_content(tmp_path: Path) -> None:
    db = tmp_path / "some.db3"
    sqlite3.connect(db).execute("create table t (x)").connection.close()
    before = db.read_bytes()
    done = cli_bounded(["score", str(RUN), "--workers", "0", "--db", str(db)], timeout_s=200)
    _one_line_exit_2(done, "not a DuckDB database")
    assert db.read_bytes() == before


def test_h4_every_connection_loads_and_installs_no_extension(tmp_path: Path) -> None:
    from uuvlab.campaign.store import ResultStore

    with ResultStore(tmp_path / "s.duckdb") as store:
        con = store._con
        assert con is not None
        got = dict(
            con.execute(
                "select name, value from duckdb_settings() "
                "where name in ('autoload_known_extensions', 'autoinstall_known_extensions')"
            ).fetchall()
        )
    assert got == {"autoload_known_extensions": "false", "autoinstall_known_extensions": "false"}


@pytest.mark.timeout(300)
def test_h6_an_existing_name_with_glob_characters_is_that_file(tmp_path: Path) -> None:
    from uuvlab.campaign.plan import find_runs

    folder = _copy("glob-name", tmp_path)
    runs = find_runs([str(folder / "run[1].bag")])
    assert [log.name for _, log in runs] == ["run[1].bag"]
    (folder / "a*b.bag").write_bytes(RUN.read_bytes())
    (folder / "axxb.bag").write_bytes(RUN.read_bytes())
    assert [log.name for _, log in find_runs([str(folder / "a*b.bag")])] == ["a*b.bag"]
    # a name that exists nowhere is still a pattern, as documented
    assert [log.name for _, log in find_runs([str(folder / "ax*.bag")])] == ["axxb.bag"]


@pytest.mark.timeout(300)
@pytest.mark.parametrize(
    ("sweep", "words"),
    [
        ("pid.kp=0:1:1000000000", ["N must be 1 to"]),
        ("nosuch=0:1:2", ["nosuch", "unknown key"]),
        ("pid.kp=NaN:1:3", ["finite"]),
        ("pid.kp=0,inf", ["finite"]),
    ],
)
def test_h12_h16_a_sweep_grid_is_bounded_and_checked_before_any_work(tmp_path: Path, sweep: str, words) -> None:
    done = cli_bounded(
        ["resim", str(RUN), "--sweep", sweep, "--db", str(tmp_path / "s.duckdb")], timeout_s=120, limit_bytes=1 << 30
    )
    _one_line_exit_2(done, *words)
    assert not (tmp_path / "s.duckdb").exists()  # refused before the store was opened


def test_h12_the_product_of_the_axes_is_bounded_too() -> None:
    from uuvlab.campaign.sweep import MAX_SWEEP_SETTINGS, parse_sweep
    from uuvlab.errors import UsageError

    assert len(parse_sweep([f"pid.kp=0:1:{MAX_SWEEP_SETTINGS}"])["pid.kp"]) == MAX_SWEEP_SETTINGS
    with pytest.raises(UsageError, match="more than"):
        parse_sweep(["pid.kp=0:1:200", "pid.kd=0:1:200"])


def test_h16_a_sweep_whose_every_run_failed_aggregates_to_no_best() -> None:
    import pandas as pd

    from uuvlab.campaign.sweep import _aggregate

    runs = pd.DataFrame(
        [{"campaign": "c resim x=1", "setting": "x=1", "status": "error", "passed": None, "credibility": None}]
    )
    table, best = _aggregate(runs, "std_deviation_deg")
    assert best is None and table["scored"].tolist() == [0]


@pytest.mark.timeout(300)
def test_h15_a_deeply_nested_check_toml_is_one_line(tmp_path: Path) -> None:
    folder = _copy("check-toml-deep", tmp_path)
    done = cli_bounded(["check", str(folder)], timeout_s=200)
    _one_line_exit_2(done, "nested too deeply")


@pytest.mark.timeout(300)
@pytest.mark.parametrize("db", ["/sys/x/u.duckdb", "{file}/x.duckdb"])
def test_h17_a_db_where_no_database_can_be_is_one_line(tmp_path: Path, db: str) -> None:
    file = tmp_path / "a-file"
    file.write_text("x")
    done = cli_bounded(["score", str(RUN), "--workers", "0", "--db", db.format(file=file)], timeout_s=200)
    _one_line_exit_2(done)


@pytest.mark.timeout(300)
def test_minor_an_infinite_tolerance_is_refused(tmp_path: Path) -> None:
    done = cli_bounded(["replay", str(RUN), "--tolerance", "inf"], timeout_s=120)
    _one_line_exit_2(done, "finite")


@pytest.mark.timeout(300)
def test_minor_a_long_bad_argument_gives_a_short_message(tmp_path: Path) -> None:
    done = cli_bounded(["score", str(RUN), "--workers", "0", "--target-deg", "x" * 100_000], timeout_s=120)
    _one_line_exit_2(done)
    assert len(done.stderr) < 3000


@pytest.mark.timeout(300)
def test_minor_a_zip_error_names_the_member_not_a_temporary_path(tmp_path: Path) -> None:
    import zipfile

    cut = tmp_path / "cut.bag"
    cut.write_bytes(RUN.read_bytes()[:3000])
    with zipfile.ZipFile(tmp_path / "c.zip", "w") as z:
        z.write(cut, "cut.bag")
    done = cli_bounded(["inspect", "--no-cache", str(tmp_path / "c.zip")], timeout_s=120)
    _one_line_exit_2(done, f"{tmp_path / 'c.zip'}:cut.bag:")
