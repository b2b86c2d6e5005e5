"""The campaign results store: an embedded DuckDB database (default ``default_db()``).

One default for the CLI and the dashboard: ``uuvlab.duckdb`` in the workspace
(``$UUVLAB_WORKSPACE``, else ``.uuvlab-workspace/`` in the repository), so a
campaign scored with ``uuvlab score`` shows on the dashboard's Campaign page;
``--db`` (and the page's database field) choose another file.

Tables:

* ``runs``: one row per (campaign, run_key, config_hash, code_version), the
  run key being the log's path relative to the folder scored: the log's
  sha256 (a column: two paths with the same bytes are two runs), path,
  campaign.toml metadata, status (``ok`` / ``error``) with the error's
  one-line message and class, time spent reading and scoring, every figure
  of ``score.FIGURES``, the failures and the full ``RunScore.to_dict()`` as JSON.
* ``issues``: the log layer's issues of each run (code, message, topic).

A database written before runs were keyed by run key (keyed by sha256) is
migrated when opened for writing: the same rows under the new key.

Each run is written in one transaction (its row and its issues together), so
a campaign killed at any point leaves only complete runs. Only the process
that owns the ``ResultStore`` writes; Dask workers return results to it.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uuvlab.metrics.catalog import FIGURES

from .errors import StoreError

if TYPE_CHECKING:  # light to import: the CLI registrar reads DEFAULT_DB before any verb runs
    import duckdb
    import pandas as pd

#: The results database's file name in a workspace.
DEFAULT_DB = "uuvlab.duckdb"


def workspace_root() -> Path:
    """``$UUVLAB_WORKSPACE``, else ``.uuvlab-workspace/`` in the repository (``uuvlab.workspace``'s root)."""
    env = os.environ.get("UUVLAB_WORKSPACE")
    return Path(env) if env else Path(__file__).resolve().parents[2] / ".uuvlab-workspace"


def default_db() -> Path:
    """The results database the CLI and the dashboard share: ``DEFAULT_DB`` in ``workspace_root()``."""
    return workspace_root() / DEFAULT_DB


KEY_COLUMNS = ("campaign", "run_key", "config_hash", "code_version")

#: Columns of ``runs`` besides the figures, with their DuckDB types.
RUN_COLUMNS = (
    ("campaign", "VARCHAR NOT NULL"),
    ("sha256", "VARCHAR NOT NULL"),
    ("config_hash", "VARCHAR NOT NULL"),
    ("code_version", "VARCHAR NOT NULL"),
    ("run_key", "VARCHAR NOT NULL"),
    ("path", "VARCHAR"),
    ("case_name", "VARCHAR"),
    ("target_deg", "DOUBLE"),
    ("expected", "VARCHAR"),
    ("status", "VARCHAR NOT NULL"),
    ("error", "VARCHAR"),
    ("error_class", "VARCHAR"),
    ("log_format", "VARCHAR"),
    ("software_version", "VARCHAR"),
    ("controller_config_hash", "VARCHAR"),
    ("hash_s", "DOUBLE"),
    ("read_s", "DOUBLE"),
    ("score_s", "DOUBLE"),
    ("cpu_s", "DOUBLE"),
    ("scored_at", "TIMESTAMP"),
)
TAIL_COLUMNS = (("failures", "VARCHAR"), ("score_json", "VARCHAR"))
ISSUE_COLUMNS = (
    ("campaign", "VARCHAR"),
    ("run_key", "VARCHAR"),
    ("sha256", "VARCHAR"),
    ("config_hash", "VARCHAR"),
    ("code_version", "VARCHAR"),
    ("code", "VARCHAR"),
    ("message", "VARCHAR"),
    ("topic", "VARCHAR"),
)
ALL_RUN_COLUMNS = tuple(name for name, _ in RUN_COLUMNS + FIGURES + TAIL_COLUMNS)


#: Every connection: no extension is loaded or fetched behind the user's back. Without this,
#: a SQLite file given as --db made DuckDB download its sqlite extension over the network.
CONNECTION_CONFIG = (("autoload_known_extensions", False), ("autoinstall_known_extensions", False))
#: A DuckDB file's magic: bytes 8-11 of its first block.
DUCKDB_MAGIC = b"DUCK"


def one_line(err: object) -> str:
    """An error's text on one line (DuckDB's messages span several)."""
    return " ".join(str(err).split())


def check_database_file(path: Path) -> None:
    """Refuse (StoreError) a --db that exists and is not a DuckDB database, by its content.

    An empty file is accepted (DuckDB starts a database in it); a folder, FIFO or device is not.
    """
    import os
    import stat

    try:
        st = os.stat(path)
    except FileNotFoundError:
        return
    except OSError as err:  # e.g. a path through a file (FILE/x.duckdb): ENOTDIR
        raise StoreError(path, f"cannot be a results database: {err.strerror or err}") from err
    if not stat.S_ISREG(st.st_mode):
        raise StoreError(path, "not a regular file: cannot be a results database")
    if st.st_size == 0:
        return
    try:
        with open(path, "rb") as fh:
            head = fh.read(12)
    except OSError as err:
        raise StoreError(path, f"cannot read: {err.strerror or err}") from err
    if head[8:12] != DUCKDB_MAGIC:
        raise StoreError(path, "not a DuckDB database (its first bytes say otherwise): refused as --db")


class ResultStore:
    """Read and write campaign results in a DuckDB file (a context manager)."""

    def __init__(self, path: str | Path | None = None, read_only: bool = False) -> None:
        import duckdb

        self.path = Path(path) if path is not None else default_db()
        self._con: duckdb.DuckDBPyConnection | None = None
        if read_only and not self.path.exists():
            raise StoreError(self.path, "no such results database (score a campaign first)")
        check_database_file(self.path)
        try:
            if not read_only:  # the workspace's folder may not exist yet on a first `uuvlab score`
                self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as err:  # a folder that cannot be made: /sys/..., or a file where a folder must be
            raise StoreError(self.path, f"cannot make its folder: {err.strerror or err}") from err
        try:
            self._con = duckdb.connect(str(self.path), read_only=read_only, config=dict(CONNECTION_CONFIG))
        except duckdb.Error as err:
            raise StoreError(self.path, f"cannot open the results database: {one_line(err)}") from err
        if not read_only:
            self._create()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the database (idempotent)."""
        con, self._con = self._con, None
        if con is not None:
            con.close()

    def _create(self) -> None:
        self._exec(f"CREATE TABLE IF NOT EXISTS runs ({_runs_schema()})")
        self._exec("CREATE TABLE IF NOT EXISTS issues (" + ", ".join(f"{n} {t}" for n, t in ISSUE_COLUMNS) + ")")
        # A database made by an older uuvlab lacks newer columns: add them (NULL for old rows).
        for table, spec in (("runs", RUN_COLUMNS + FIGURES + TAIL_COLUMNS), ("issues", ISSUE_COLUMNS)):
            have = {
                r[0]
                for r in self._exec(
                    "SELECT column_name FROM information_schema.columns WHERE table_name = ?", [table]
                ).fetchall()
            }
            for name, kind in spec:
                if name not in have and "NOT NULL" not in kind:
                    self._exec(f"ALTER TABLE {table} ADD COLUMN {name} {kind}")
        pk = self._exec(
            "SELECT constraint_column_names FROM duckdb_constraints() "
            "WHERE table_name = 'runs' AND constraint_type = 'PRIMARY KEY'"
        ).fetchall()
        if not pk or tuple(pk[0][0]) != KEY_COLUMNS:
            self._rekey()

    def _rekey(self) -> None:
        """Key an older ``runs`` table by run key (it was keyed by sha256), in one transaction.

        Rows without a run key take their path; of rows that now share a key the
        one scored last is kept. Issues take their run's key.
        """
        cols = ", ".join(ALL_RUN_COLUMNS)
        picked = ", ".join(
            "COALESCE(run_key, path, sha256) AS run_key" if c == "run_key" else c for c in ALL_RUN_COLUMNS
        )
        part = "campaign, COALESCE(run_key, path, sha256), config_hash, code_version"
        old_key = " AND ".join(f"o.{k} = issues.{k}" for k in ("campaign", "sha256", "config_hash", "code_version"))
        steps = (
            "ALTER TABLE runs RENAME TO runs_by_sha256",
            f"CREATE TABLE runs ({_runs_schema()})",
            f"INSERT INTO runs ({cols}) SELECT {cols} FROM (SELECT {picked}, row_number() OVER "
            f"(PARTITION BY {part} ORDER BY scored_at DESC NULLS LAST) AS _n FROM runs_by_sha256) WHERE _n = 1",
            f"UPDATE issues SET run_key = COALESCE(o.run_key, o.path, o.sha256) FROM runs_by_sha256 o "
            f"WHERE issues.run_key IS NULL AND {old_key}",
            "DROP TABLE runs_by_sha256",
        )
        self._transaction(steps)

    def _transaction(self, statements: Iterable[str]) -> None:
        """Run ``statements`` in one transaction (rolled back on any error)."""
        self._exec("BEGIN TRANSACTION")
        try:
            for sql in statements:
                self._exec(sql)
            self._exec("COMMIT")
        except BaseException:
            self._rollback()
            raise

    def _rollback(self) -> None:
        if self._con is not None:
            try:
                self._con.execute("ROLLBACK")
            except Exception:  # noqa: BLE001 - the original error is the one to report
                pass

    def _exec(self, sql: str, params: Iterable[Any] | None = None) -> duckdb.DuckDBPyConnection:
        import duckdb

        if self._con is None:
            raise StoreError(self.path, "the results database is closed")
        try:
            return self._con.execute(sql, list(params) if params is not None else None)
        except duckdb.Error as err:
            raise StoreError(self.path, f"database error: {err}") from err

    def stored_sha256s(self, campaign: str, config_hash: str, code_version: str) -> dict[str, str]:
        """run key -> sha256 of the runs already stored under these keys (scored or failed)."""
        rows = self._exec(
            "SELECT run_key, sha256 FROM runs WHERE campaign = ? AND config_hash = ? AND code_version = ?",
            [campaign, config_hash, code_version],
        ).fetchall()
        return {r[0]: r[1] for r in rows}

    def write_run(self, row: Mapping[str, Any], issues: Iterable[Mapping[str, Any]] = ()) -> None:
        """Store one run (replacing an older row with the same key) in one transaction."""
        for column in KEY_COLUMNS + ("sha256", "status"):
            if not row.get(column):
                raise StoreError(self.path, f"run row without {column!r}")
        values = [_db_value(row.get(name)) for name in ALL_RUN_COLUMNS]
        key: list[Any] = [row[k] for k in KEY_COLUMNS]
        where = " AND ".join(f"{k} = ?" for k in KEY_COLUMNS)
        self._exec("BEGIN TRANSACTION")
        try:
            self._exec(f"DELETE FROM runs WHERE {where}", key)
            self._exec(f"DELETE FROM issues WHERE {where}", key)
            self._exec(
                f"INSERT INTO runs ({', '.join(ALL_RUN_COLUMNS)}) VALUES ({', '.join('?' for _ in ALL_RUN_COLUMNS)})",
                values,
            )
            names = ", ".join(n for n, _ in ISSUE_COLUMNS)
            for issue in issues:
                self._exec(
                    f"INSERT INTO issues ({names}) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                    [row["campaign"], row["run_key"], row["sha256"], row["config_hash"], row["code_version"]]
                    + [issue.get("code"), issue.get("message"), issue.get("topic")],
                )
            self._exec("COMMIT")
        except BaseException:
            self._rollback()
            raise

    def runs(self, campaign: str | None = None) -> pd.DataFrame:
        """The ``runs`` table (of one campaign), ordered by campaign, run key and time scored."""
        sql = "SELECT * FROM runs"
        params: list[Any] = []
        if campaign is not None:
            sql += " WHERE campaign = ?"
            params.append(campaign)
        return self._exec(sql + " ORDER BY campaign, run_key, scored_at", params).df()

    def issues(self, campaign: str | None = None) -> pd.DataFrame:
        """The ``issues`` table (of one campaign)."""
        sql, params = "SELECT * FROM issues", []
        if campaign is not None:
            sql, params = sql + " WHERE campaign = ?", [campaign]
        return self._exec(sql, params).df()

    def campaigns(self) -> list[str]:
        """Names of the campaigns in the database."""
        return [r[0] for r in self._exec("SELECT DISTINCT campaign FROM runs ORDER BY campaign").fetchall()]


def _runs_schema() -> str:
    """The column list and key of the ``runs`` table."""
    cols = ", ".join(f"{n} {t}" for n, t in RUN_COLUMNS + FIGURES + TAIL_COLUMNS)
    return f"{cols}, PRIMARY KEY ({', '.join(KEY_COLUMNS)})"


def _db_value(value: Any) -> Any:
    """Python value for a DuckDB parameter (lists and dicts as JSON text)."""
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value)
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        return value.item()
    return value


def latest_per_run(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per run key: the one scored last (a campaign re-scored with new settings keeps old rows)."""
    if runs.empty:
        return runs
    return (
        runs.sort_values(["run_key", "scored_at"], kind="stable")
        .drop_duplicates("run_key", keep="last")
        .reset_index(drop=True)
    )


__all__ = ["DEFAULT_DB", "ResultStore", "default_db", "latest_per_run", "workspace_root", "ALL_RUN_COLUMNS"]
