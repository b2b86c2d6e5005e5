"""Every committed dataset log, and the same run written in every format, open into the same MissionLog.

The run is re-simulated exactly as ``uuvlab.datasets`` makes it (fixed
scenario and seed), written by the writers in all five formats, and each
copy must give the dataset log's tables bit for bit.
"""

from __future__ import annotations

import pytest

from tests.logs.paths import REPO
from uuvlab.datasets import DATASETS
from uuvlab.logs import columns, open_log
from uuvlab.logs.writers import FORMATS, write_log
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario


@pytest.mark.timeout(120)
@pytest.mark.parametrize("ds", DATASETS, ids=[f"{d.folder}/{d.filename}" for d in DATASETS])
def test_dataset_log_equals_its_run_in_every_format(ds, tmp_path):
    path = REPO / "datasets" / ds.folder / ds.filename
    if not path.exists():
        pytest.skip(f"{path} not generated (make datasets)")
    log = open_log(path, cache=False)
    assert log.meta.format.startswith(ds.fmt)
    assert not [i for i in log.issues if i.code in ("salvaged", "fewer-messages", "undecodable", "missing-type")]
    assert not log.heading.empty and not log.plan.empty and not log.thrusters.empty
    run = simulate(get_scenario(ds.scenario), duration_s=ds.duration_s)
    assert log.meta.message_count == len(run.records)
    for fmt in FORMATS:
        other = open_log(write_log(run.records, tmp_path / f"copy-{fmt}", fmt), cache=False)
        assert other.meta.message_count == log.meta.message_count
        for t in columns.TABLES:
            assert getattr(other, t).equals(getattr(log, t)), (fmt, t)
        assert other.config_json == log.config_json
        assert other.issues == log.issues, fmt
