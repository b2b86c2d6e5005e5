"""Campaigns of foreign logs: topic maps (file, per run, command line), given targets, one ``uuvlab score`` run.

The folder mixes a uuvlab dataset log, a Gazebo-style BlueROV2 bag read through
the map ``uuvlab inspect --suggest-map`` printed for it, and an IMU-only bag
scored against a target schedule from campaign.toml. To add a kind of log
(ArduSub, say), write it in ``mixed`` and add its expectation to ``EXPECT``.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import duckdb
import pytest

from tests.logs import gazebo as gz

REPO = Path(__file__).resolve().parents[2]
UUVLAB = [sys.executable, "-m", "uuvlab.cli"]
S = 1_000_000_000


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(UUVLAB + list(args), cwd=cwd, capture_output=True, text=True, timeout=300)


_RENAMES = {
    "/compass/heading": "/nav/compass",
    "/heading/target": "/ops/heading_target",
    **{f"/sonar/{p}": f"/ping/{p}" for p in ("bow_right", "stern_right", "bow_left", "stern_left")},
}
_RENAMED_MAP = "\n".join(
    [
        '[heading]\ntopic = "/nav/compass"\nfield = "heading_deg"',
        '[target]\ntopic = "/ops/heading_target"\nfield = "heading_deg"',
        *(
            f'[[ranges]]\ntopic = "/ping/{p}"\nprobe = "{p}"\nfield = "range"\nmin_field = "min_range"\n'
            'max_field = "max_range"'
            for p in ("bow_right", "stern_right", "bow_left", "stern_left")
        ),
        *(
            f'[{s}]\ntopic = "{t}"'
            for s, t in (
                ("plan", "/heading/plan"),
                ("control", "/heading/control"),
                ("thrusters", "/thrusters/command"),
                ("config", "/uuvlab/config"),
            )
        ),
    ]
)


def _renamed_run(path: Path) -> Path:
    """A simulated run whose compass, target and sonar topics carry other names (a vehicle of its own):
    written by uuvlab, then copied connection by connection with rosbags under the new names."""
    from rosbags.rosbag1 import Reader as Reader1
    from rosbags.rosbag1 import Writer as Writer1

    from uuvlab.logs.writers import write_log
    from uuvlab.sim.runner import simulate
    from uuvlab.sim.scenarios import get_scenario

    src = path.with_name("contract.bag")
    write_log(simulate(get_scenario("paper-case-1"), duration_s=6.0).records, src, "ros1")
    with Reader1(src) as r, Writer1(path) as w:
        out = {}
        for c in r.connections:
            name = _RENAMES.get(c.topic, c.topic)
            out[c.id] = w.add_connection(name, c.msgtype, msgdef=c.msgdef.data, md5sum=c.digest)
        for c, t, data in r.messages():
            w.write(out[c.id], t, data)
    return path


CAMPAIGN_TOML = """\
name = "mixed"
[window]
kind = "whole"
[runs."foreign/gz"]
topic_map = "gz.toml"
[runs."imu-only"]
target_deg = [[0.0, 45.0], [2.0, 50.0]]
"""


@pytest.fixture(scope="module")
def mixed(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("mixed")
    (root / "uuvlab").mkdir()
    shutil.copy(REPO / "datasets" / "paper" / "case-1.bag", root / "uuvlab" / "case-1.bag")
    (root / "foreign").mkdir()
    bag = gz.write_gazebo_bag(root / "foreign" / "gz", duration_s=12.0)
    r = _cli("inspect", str(bag), "--suggest-map", "--no-cache", cwd=root)
    assert r.returncode == 0, r.stderr
    (root / "gz.toml").write_text(r.stdout)  # exactly the map inspect suggests, nothing added
    gz.write_imu_only(root / "imu-only", 50.0, 4.0)
    (root / "campaign.toml").write_text(CAMPAIGN_TOML)
    return root


def _rows(db: Path) -> dict[str, dict]:
    con = duckdb.connect(str(db), read_only=True)
    try:
        cur = con.execute("SELECT * FROM runs")
        names = [d[0] for d in cur.description]
        return {r[names.index("run_key")]: dict(zip(names, r)) for r in cur.fetchall()}
    finally:
        con.close()


def test_one_score_run_scores_uuvlab_foreign_and_heading_only_logs(mixed, tmp_path):
    db = tmp_path / "r.duckdb"
    r = _cli("score", str(mixed), "--db", str(db), "--workers", "0", "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = _rows(db)
    assert set(rows) == {"uuvlab/case-1.bag", "foreign/gz", "imu-only"}
    assert all(row["status"] == "ok" for row in rows.values()), rows
    gzr = rows["foreign/gz"]
    # the Gazebo run: Table 6 over a window inside the log (sim time put onto the log's clock)
    assert 0.0 <= gzr["window_start_s"] <= gzr["window_end_s"] <= gzr["duration_s"]
    assert gzr["target_source"] == "topic" and gzr["max_abs_deviation_deg"] == pytest.approx(20.0, abs=1e-6)
    # the heading-only run, by hand: heading 50 deg; target 45 deg for 2 s then 50: e = 5 (20 samples), 0 (20)
    imu = rows["imu-only"]
    assert imu["target_source"] == "given"
    assert imu["max_abs_deviation_deg"] == pytest.approx(5.0, abs=1e-9)
    assert imu["mean_deviation_deg"] == pytest.approx(2.5, abs=1e-9)
    assert imu["std_deviation_deg"] == pytest.approx(2.5, abs=1e-9)
    assert "target given (45 deg from 0 s, 50 deg from 2 s), the log has none: imu-only" in r.stdout
    assert rows["uuvlab/case-1.bag"]["target_source"] == "topic"


def test_a_changed_map_scores_that_run_again(mixed, tmp_path):
    folder = shutil.copytree(mixed, tmp_path / "c")
    db = tmp_path / "r.duckdb"
    assert _cli("score", str(folder), "--db", str(db), "--workers", "0", "--quiet", cwd=tmp_path).returncode == 0
    again = _cli("score", str(folder), "--db", str(db), "--workers", "0", "--quiet", cwd=tmp_path)
    assert "(0 scored now, 3 already in the database)" in again.stdout
    # the IMU instead of the estimator, as the suggested map's commented alternative offers
    text = (
        (folder / "gz.toml")
        .read_text()
        .replace(gz.ESTIMATE, gz.IMU, 1)
        .replace('"pose.pose.orientation"', '"orientation"', 1)
    )
    (folder / "gz.toml").write_text(text)
    third = _cli("score", str(folder), "--db", str(db), "--workers", "0", "--quiet", cwd=tmp_path)
    assert "(1 scored now, 2 already in the database)" in third.stdout, third.stdout


@pytest.mark.slow
def test_command_line_map_and_target_and_replay_through_maps(mixed, tmp_path):
    db = tmp_path / "r.duckdb"
    imu = shutil.copytree(mixed / "imu-only", tmp_path / "alone" / "imu-only")  # no campaign.toml above it
    no_target = _cli("score", str(imu), "--db", str(tmp_path / "n.duckdb"), "--workers", "0", "--quiet", cwd=tmp_path)
    assert no_target.returncode == 1 and "--target-deg" in no_target.stdout  # says how to give one
    r = _cli("score", str(imu), "--target-deg", "47.5", "--db", str(db), "--workers", "0", "--quiet", cwd=tmp_path)
    assert r.returncode == 0 and "target given (fixed 47.5 deg)" in r.stdout, r.stdout + r.stderr
    # replay through a map: a uuvlab run recorded under other topic names, read back with its map
    renamed = _renamed_run(tmp_path / "renamed.bag")
    mapfile = tmp_path / "renamed.toml"
    mapfile.write_text(_RENAMED_MAP)
    rp = _cli(
        "score",
        str(renamed),
        "--topic-map",
        str(mapfile),
        "--replay",
        "--db",
        str(db),
        "--workers",
        "0",
        "--quiet",
        cwd=tmp_path,
    )
    assert rp.returncode == 0, rp.stdout + rp.stderr
    assert _rows(db)["renamed.bag"]["replay_verdict"] == "IDENTICAL"
    re = _cli("replay", str(renamed), "--topic-map", str(mapfile), cwd=tmp_path)
    assert re.returncode == 0 and "IDENTICAL" in re.stdout, re.stdout + re.stderr
    bad = _cli("score", str(imu), "--target-deg", "north", "--db", str(db), cwd=tmp_path)
    assert bad.returncode == 2 and "--target-deg" in bad.stderr and "Traceback" not in bad.stderr


def test_campaign_toml_maps_inline_by_file_and_per_run_and_their_errors(tmp_path):
    from uuvlab.campaign.plan import MapText, plan_campaign
    from uuvlab.logs.topicmap import parse_map
    from uuvlab.metrics.errors import SettingsError

    for name in ("a.bag", "b.bag", "c.bag"):
        shutil.copy(REPO / "datasets" / "paper" / "case-1.bag", tmp_path / name)
    (tmp_path / "run.toml").write_text('[heading]\ntopic = "/nav/heading"\nfield = "data"\nstamp = "log_time"\n')
    (tmp_path / "campaign.toml").write_text(
        'name = "m"\n'
        '[topic_map.heading]\ntopic = "/imu"\nfield = "orientation"\nconvert = "enu_quat_to_heading"\n'
        '[[topic_map.ranges]]\ntopic = "/r"\nprobe = "bow_left"\n'
        '[runs."b.bag"]\ntopic_map = "run.toml"\n'
        '[runs."c.bag"]\ntopic_map = { target = { topic = "/t", field = "data" } }\n'
    )
    tasks = {Path(t.path).name: t for t in plan_campaign([str(tmp_path)])}
    top = parse_map(tasks["a.bag"].topic_map.text)
    assert [(s.signal, s.topic) for s in top.sources] == [("heading", "/imu"), ("ranges", "/r")]
    assert parse_map(tasks["b.bag"].topic_map.text).for_signal("heading")[0].topic == "/nav/heading"
    assert parse_map(tasks["c.bag"].topic_map.text).for_signal("target")[0].topic == "/t"
    # the map is part of the key: three maps, three keys; the same map text, the same key
    assert len({t.config_hash for t in tasks.values()}) == 3
    assert MapText("[heading]\ntopic = '/x'\n", "a").digest() == MapText('[heading]\ntopic = "/x"\n', "b").digest()
    (tmp_path / "campaign.toml").write_text('[runs."a.bag"]\ntopic_map = "nope.toml"\n')
    with pytest.raises(SettingsError, match=r"runs\.a\.bag\.topic_map.*nope\.toml"):
        plan_campaign([str(tmp_path)])
    (tmp_path / "campaign.toml").write_text('[runs."a.bag"]\ntarget_deg = [[5, 1], [2, 3]]\n')
    with pytest.raises(SettingsError, match=r"runs\.a\.bag\.target_deg.*increase"):
        plan_campaign([str(tmp_path)])
