"""One store for the CLI and the dashboard: `uuvlab score` (no --db) lands on the Campaign page with no flag.

`uuvlab score` runs as a subprocess with UUVLAB_WORKSPACE set to tmp_path, as a
user's shell would; the page is Streamlit's AppTest over the same workspace.
`--db` writes elsewhere (the workspace's database is left alone) and the page
opens that file by its path; a file that is no results database is one line.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from streamlit.testing.v1 import AppTest

from .conftest import APP, DATASETS

PAPER = DATASETS / "paper"


def _score(*extra: str, env: dict[str, str]) -> None:
    subprocess.run(
        [sys.executable, "-m", "uuvlab.cli", "score", str(PAPER), "--workers", "0", "--quiet", *extra],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )


def _board(at: AppTest):
    board = next(d.value for d in at.dataframe if "result" in getattr(d.value, "columns", []))
    return getattr(board, "data", board)


def _campaign_page() -> AppTest:
    at = AppTest.from_file(str(APP), default_timeout=120)
    at.run()
    at.switch_page("views/campaign.py").run()
    assert not at.exception
    return at


def test_cli_default_database_is_the_dashboards(workspace_env, tmp_path: Path) -> None:
    env = dict(os.environ)  # UUVLAB_WORKSPACE = workspace_env (conftest)
    _score(env=env)
    assert (workspace_env / "uuvlab.duckdb").is_file()  # in the workspace, not in the current folder
    at = _campaign_page()
    # no flag, no click: the campaign scored last is on the page
    assert any(h.value == "Scoreboard: paper" for h in at.subheader)
    assert set(_board(at)["run_key"]) == {"case-1.bag", "case-2.mcap", "case-3"}
    assert str(workspace_env / "uuvlab.duckdb") in at.expander[0].label


def test_db_flag_writes_elsewhere_and_the_page_opens_that_file(workspace_env, tmp_path: Path) -> None:
    other = tmp_path / "elsewhere" / "results.duckdb"
    other.parent.mkdir()
    _score("--db", str(other), "--campaign", "paper-elsewhere", env=dict(os.environ))
    assert other.is_file() and not (workspace_env / "uuvlab.duckdb").exists()
    at = _campaign_page()
    assert not any(h.value.startswith("Scoreboard") for h in at.subheader)  # the workspace's holds none
    at.text_input(key="camp_db_path").set_value(str(other))
    at.button(key="camp_db_open").click().run()
    assert not at.exception and not at.error
    assert any(h.value == "Scoreboard: paper-elsewhere" for h in at.subheader)
    assert len(_board(at)) == 3
    # a file that is not a results database: one line naming it, the page keeps its database
    junk = tmp_path / "junk.duckdb"
    junk.write_bytes(b"not a database")
    at.text_input(key="camp_db_path").set_value(str(junk))
    at.button(key="camp_db_open").click().run()
    assert not at.exception
    assert at.error and "junk.duckdb" in at.error[0].value
    assert any(h.value == "Scoreboard: paper-elsewhere" for h in at.subheader)
