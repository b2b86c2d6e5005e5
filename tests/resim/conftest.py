"""Logs for the resim tests: the committed datasets, and copies of them written by the real writers."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import pytest

from uuvlab.datasets import DATASETS, Dataset
from uuvlab.logs.contract import ConfigText, Record
from uuvlab.logs.writers import write_log
from uuvlab.onboard.topics import CONFIG_TOPIC
from uuvlab.sim import get_scenario, simulate

ROOT = Path(__file__).resolve().parents[2] / "datasets"


def dataset(filename: str) -> Dataset:
    """The catalogue entry of a committed dataset."""
    return next(d for d in DATASETS if d.filename == filename)


def dataset_path(filename: str) -> Path:
    """Where a committed dataset lies."""
    ds = dataset(filename)
    return ROOT / ds.folder / ds.filename


def dataset_records(filename: str) -> list[Record]:
    """The records the committed dataset was written from (the simulator re-makes them bit for bit:
    tests/sim/test_datasets.py; the copies' tables are compared with the committed log's too)."""
    ds = dataset(filename)
    return list(simulate(get_scenario(ds.scenario), duration_s=ds.duration_s).records)


def without_scenario(records: list[Record]) -> list[Record]:
    """The same records with the ``scenario`` entry taken out of /uuvlab/config."""
    out = []
    for r in records:
        if r.topic == CONFIG_TOPIC and isinstance(r.message, ConfigText):
            doc = json.loads(r.message.json)
            doc.pop("scenario")
            r = replace(r, message=ConfigText(json.dumps(doc, sort_keys=True)))
        out.append(r)
    return out


@pytest.fixture(scope="session")
def copy_without_scenario(tmp_path_factory: pytest.TempPathFactory) -> Callable[[str], Path]:
    """copy_without_scenario(filename) -> a copy of the dataset, in its format, minus the scenario."""
    root = tmp_path_factory.mktemp("no-scenario")
    made: dict[str, Path] = {}

    def make(filename: str) -> Path:
        if filename not in made:
            ds = dataset(filename)
            made[filename] = write_log(
                without_scenario(dataset_records(filename)), root / ds.filename, ds.fmt, compression=ds.compression
            )
        return made[filename]

    return make
