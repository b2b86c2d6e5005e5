"""log_of_records: a simulated run as a MissionLog in memory equals the same records written by
the real writers and read back by open_log, table for table (so scores of re-simulated runs are
those of logs read back)."""

from __future__ import annotations

from pathlib import Path

import pytest

from uuvlab.logs import open_log
from uuvlab.logs.writers import write_log
from uuvlab.resim.memlog import log_of_records
from uuvlab.sim import get_scenario, simulate


@pytest.mark.parametrize(
    ("scenario", "fmt"),
    [("pool-recorder-jitter", "mcap"), ("pool-dead-probe", "ros1"), ("paper-case-1", "ros2-sqlite3")],
)
def test_in_memory_log_equals_the_log_read_back(scenario: str, fmt: str, tmp_path: Path) -> None:
    run = simulate(get_scenario(scenario), duration_s=8.0)
    mem = log_of_records(run.records, "mem")
    disk = open_log(write_log(run.records, tmp_path / "run", fmt), cache=False)
    for name, table in disk.tables.items():
        assert len(table) > 0 or name == "target", name
        assert list(mem.tables[name].columns) == list(table.columns), name
        assert mem.tables[name].equals(table), name
    assert (mem.meta.start_ns, mem.meta.end_ns, mem.meta.message_count) == (
        disk.meta.start_ns,
        disk.meta.end_ns,
        disk.meta.message_count,
    )
    assert mem.config_json == disk.config_json
    assert mem.controller_config() == disk.controller_config()


@pytest.mark.parametrize("scenario", ["pool-dropout-burst", "paper-case-3"])
def test_tables_from_columns_equal_tables_from_records(scenario: str) -> None:
    from uuvlab.resim.memlog import log_of_columns

    run = simulate(get_scenario(scenario), duration_s=30.0)
    assert run.columns is not None
    cols, recs = log_of_columns(run.columns, "mem"), log_of_records(run.records, "mem")
    for name, table in recs.tables.items():
        assert list(cols.tables[name].columns) == list(table.columns), name
        assert cols.tables[name].dtypes.equals(table.dtypes), name
        assert cols.tables[name].equals(table), name
    assert cols.meta == recs.meta
    assert cols.config_json == recs.config_json
