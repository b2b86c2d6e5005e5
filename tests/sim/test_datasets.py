"""The committed datasets: current with the simulator, regenerated deterministically, small."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest

from uuvlab.datasets import DATASETS, Dataset, generate
from uuvlab.logs import open_log
from uuvlab.onboard.topics import COMPASS_TOPIC, PLAN_TOPIC
from uuvlab.sim import get_scenario, simulate

ROOT = Path(__file__).resolve().parents[2] / "datasets"


def _size(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file()) if path.is_dir() else path.stat().st_size


def test_every_dataset_is_committed_with_a_readme_line_and_the_total_is_small() -> None:
    readme = (ROOT / "README.md").read_text()
    for ds in DATASETS:
        path = ROOT / ds.folder / ds.filename
        assert path.exists(), f"{path} missing: run make datasets"
        assert f"`{ds.folder}/{ds.filename}`" in readme
    total = sum(_size(ROOT / ds.folder / ds.filename) for ds in DATASETS)
    assert total < 10_000_000


@pytest.mark.parametrize("filename", ["case-3", "12-recorder-jitter"])
def test_committed_logs_decode_to_what_the_simulator_produces_now(filename: str) -> None:
    ds = next(d for d in DATASETS if d.filename == filename)
    run = simulate(get_scenario(ds.scenario), duration_s=ds.duration_s)
    log = open_log(ROOT / ds.folder / ds.filename, cache=False)
    heading = log.tables["heading"]
    expected = [r.message for r in run.topic(COMPASS_TOPIC)]
    assert heading["stamp_ns"].tolist() == [m.stamp_ns for m in expected]
    assert np.array_equal(heading["heading_deg"].to_numpy(), np.array([m.heading_deg for m in expected]))
    plan = log.tables["plan"]
    assert np.array_equal(
        plan["alpha3_deg"].to_numpy(), np.array([r.message.alpha3_deg for r in run.topic(PLAN_TOPIC)])
    )


def test_regeneration_replaces_and_decodes_to_the_same_content(tmp_path: Path) -> None:
    sets = (
        Dataset("x", "a.bag", "pool-dead-probe", "ros1", "bz2", 6.0),
        Dataset("x", "b", "paper-case-3", "ros2-mcap", "zstd", 6.0),
    )
    generate(tmp_path, out=io.StringIO(), datasets=sets, study=False)
    first = {d.filename: open_log(tmp_path / d.folder / d.filename, cache=False).tables for d in sets}
    readme = (tmp_path / "README.md").read_text()
    inode = (tmp_path / "x" / "a.bag").stat().st_ino
    generate(tmp_path, out=io.StringIO(), datasets=sets, study=False)
    assert (tmp_path / "x" / "a.bag").stat().st_ino != inode  # really rewritten
    assert (tmp_path / "README.md").read_text() == readme
    for d in sets:
        again = open_log(tmp_path / d.folder / d.filename, cache=False).tables
        assert again.keys() == first[d.filename].keys()
        for name, table in again.items():
            assert table.equals(first[d.filename][name]), (d.filename, name)
    assert sorted(p.name for p in (tmp_path / "x").iterdir()) == ["a.bag", "b", "campaign.toml"]  # no staging left


def test_replay_engine_reruns_the_datasets_exactly_and_jitter_needs_the_links() -> None:
    from uuvlab.replay import replay

    jitter = open_log(ROOT / "pool-campaign" / "12-recorder-jitter", cache=False)
    calm = open_log(ROOT / "paper" / "case-3", cache=False)
    assert replay(jitter, order="links").verdict == "IDENTICAL"
    assert replay(jitter, order="log").verdict == "DIVERGED"  # the recorder's order is not the node's
    assert replay(calm, order="links").verdict == "IDENTICAL"
    assert replay(calm, order="log").verdict == "IDENTICAL"  # no jitter: log order is consumption order


def test_rosbags_anyreader_decodes_every_message_of_every_dataset() -> None:
    from rosbags.highlevel import AnyReader

    from uuvlab.logs.types import typestore

    for ds in DATASETS:
        path = ROOT / ds.folder / ds.filename
        run_topics = set()
        with AnyReader([path], default_typestore=typestore("ros2")) as reader:
            count = 0
            for conn, _t, raw in reader.messages():
                reader.deserialize(raw, conn.msgtype)
                run_topics.add(conn.topic)
                count += 1
            assert count == reader.message_count > 1000, ds.filename
        assert "/uuvlab/config" in run_topics and "/sim/ground_truth" in run_topics, ds.filename


def test_campaign_files_name_every_run_and_the_expected_verdicts_hold() -> None:
    import tomllib

    from uuvlab.datasets import CAMPAIGN_WINDOW_FROM_S
    from uuvlab.metrics import Window, score_run

    for folder, start in CAMPAIGN_WINDOW_FROM_S.items():
        toml = tomllib.loads((ROOT / folder / "campaign.toml").read_text())
        runs = [d for d in DATASETS if d.folder == folder]
        assert sorted(toml["runs"]) == sorted(d.filename for d in runs)
        window = Window.from_time(start) if start is not None else Window.arrival()
        for ds in runs:
            score = score_run(open_log(ROOT / folder / ds.filename, cache=False), window=window)
            assert score.passed == (toml["runs"][ds.filename]["expected"] == "pass"), ds.filename
