"""A topic map may name an ArduPilot message bare, ``topic = "ATT"``, as issue 14 writes it.

Expectations are read from tests/data/ardusub/small.BIN with pymavlink's own
DataFlash reader, not through uuvlab; the scores of the bare map are compared
with those of the same map written with '/' names, both through the real CLI.
"""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import numpy as np
import pytest
from pymavlink import DFReader

from uuvlab.cli import main
from uuvlab.logs import open_log, parse_map
from uuvlab.logs.errors import TopicMapError

from .paths import DATA

BIN = DATA / "ardusub" / "small.BIN"
#: heading from the EKF's AHR2 (not the built-in ATT.Yaw), so a map that was ignored would show
SCORED = '[heading]\ntopic = "{0}AHR2"\nfield = "Yaw"\n\n[target]\ntopic = "{0}ATT"\nfield = "DesYaw"\n'


#: columns that differ between any two runs (where the copy lies, how long each step took)
_PER_RUN = ("path", "scored_at", "cpu_s", "read_s", "score_s", "hash_s")


def _pymavlink(kind: str, field: str) -> np.ndarray:
    """Every ``kind.field`` of small.BIN as pymavlink reads it."""
    r = DFReader.DFReader_binary(str(BIN))
    out = []
    while (m := r.recv_match(type=kind)) is not None:
        out.append(getattr(m, field))
    return np.asarray(out, dtype=float)


def _score(tmp_path: Path, name: str, map_text: str) -> dict[str, str]:
    """``uuvlab score --topic-map`` of small.BIN alone: its CSV row."""
    work = tmp_path / name
    (work / "runs").mkdir(parents=True)
    shutil.copyfile(BIN, work / "runs" / BIN.name)
    (work / "map.toml").write_text(map_text, encoding="utf-8")
    argv = ["score", str(work / "runs"), "--topic-map", str(work / "map.toml"), "--db", str(work / "r.duckdb")]
    argv += ["--csv", str(work / "runs.csv"), "--workers", "0", "--quiet", "--window", "whole", "--no-cache"]
    assert main(argv) == 0
    with (work / "runs.csv").open() as f:
        (row,) = list(csv.DictReader(f))
    return row


def test_bare_names_score_like_slash_names(tmp_path: Path) -> None:
    bare = _score(tmp_path, "bare", SCORED.format(""))
    slash = _score(tmp_path, "slash", SCORED.format("/"))
    # small.BIN was flown in MANUAL: no heading controller, so NOT EVALUATED with the reason (issue 23)
    assert bare["status"] == "not_evaluated"
    assert {k: v for k, v in bare.items() if k not in _PER_RUN} == {k: v for k, v in slash.items() if k not in _PER_RUN}
    # and the map was used: the heading is AHR2.Yaw and the target ATT.DesYaw, worked out here
    log = open_log(BIN, parse_map(SCORED.format("")), cache=False)
    assert np.allclose(log.heading.heading_deg.to_numpy(), _pymavlink("AHR2", "Yaw") % 360.0)
    assert np.allclose(log.target.heading_deg.to_numpy(), _pymavlink("ATT", "DesYaw") % 360.0)


def test_bare_heading_reads_att_yaw() -> None:
    tm = parse_map('[heading]\ntopic = "ATT"\nfield = "Yaw"\n\n[target]\ntopic = "AHR2"\nfield = "Yaw"\n')
    assert [s.topic for s in tm.sources] == ["/ATT", "/AHR2"]
    log = open_log(BIN, tm, cache=False)
    assert np.allclose(log.heading.heading_deg.to_numpy(), _pymavlink("ATT", "Yaw") % 360.0)
    assert np.allclose(log.target.heading_deg.to_numpy(), _pymavlink("AHR2", "Yaw") % 360.0)


@pytest.mark.parametrize("topic", ["", "   ", "\t"])
def test_empty_topic_is_one_line_error(topic: str) -> None:
    with pytest.raises(TopicMapError) as err:
        parse_map(f'[heading]\ntopic = "{topic}"\nfield = "Yaw"\n', "m.toml")
    text = str(err.value)
    assert "\n" not in text and "m.toml" in text and "[heading] topic must name a topic" in text
