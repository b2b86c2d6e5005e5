"""The heading node on Debian's Python: its imports, its generated types, and a malformed config.

The node and the vehicle node run under /usr/bin/python3 with python3-rospy,
outside the venv; these tests run them there.
"""

from __future__ import annotations

import ast
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from uuvlab.cli import main as cli_main
from uuvlab.live.run import SYSTEM_PYTHON, LiveError, live_test
from uuvlab.live.session import REPO_ROOT, free_port, ros_env
from uuvlab.logs.types import typestore
from uuvlab.onboard import ControllerConfig

pytestmark = [pytest.mark.ros, pytest.mark.xdist_group("ros")]

NODE = Path(REPO_ROOT) / "uuvlab" / "onboard" / "ros1_node.py"


def _node(args: list[str], tmp_path: Path) -> subprocess.CompletedProcess:
    # A master URI on a loopback port nobody listens on: a config error must stop the node before it connects.
    env = ros_env(free_port(), str(tmp_path / "ros-home"))
    return subprocess.run(
        [SYSTEM_PYTHON, "-m", "uuvlab.onboard.ros1_node", *args], env=env, capture_output=True, text=True, timeout=60
    )


@pytest.mark.parametrize(
    "name, text, problem",
    [
        ("syntax.json", '{"pid": {"kp": 0.5,,}}', "not valid JSON"),
        ("unknown.json", '{"pid": {"kpp": 0.5}}', "'pid.kpp': unknown key"),
        ("type.json", '{"controller": {"pid": {"kp": "fast"}}}', "'pid.kp': expected a number"),
        ("range.json", '{"planner": {"min_range_m": 2.0, "max_range_m": 1.0}}', "must exceed min_range_m"),
        ("section.json", '{"allocator": 3}', "'allocator': expected a table"),
        ("bad.toml", "[pid\nkp = 1", "not valid TOML"),
        ("rule.toml", '[planner]\nrule = "fuzzy"\n', "'planner.rule': 'fuzzy' is not one of geometric, paper"),
    ],
)
def test_malformed_config_refuses_to_start_with_one_line(
    ros: None, tmp_path: Path, name: str, text: str, problem: str
) -> None:
    path = tmp_path / name
    path.write_text(text)
    done = _node(["--config", str(path)], tmp_path)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith(f"uuvlab-heading-node: error: config {path}: ")
    assert problem in lines[0]
    assert done.stdout == ""


def test_missing_config_file(ros: None, tmp_path: Path) -> None:
    done = _node(["--config", str(tmp_path / "nope.json")], tmp_path)
    assert done.returncode == 2
    assert done.stderr.strip() == (
        f"uuvlab-heading-node: error: config {tmp_path / 'nope.json'}: cannot read it (No such file or directory)"
    )


def test_good_configs_load_as_the_library_reads_them(ros: None, tmp_path: Path) -> None:
    want = ControllerConfig().with_overrides({"pid.kp": 0.6, "planner.rule": "paper"}).to_dict()
    (tmp_path / "c.json").write_text(json.dumps({"controller": {"pid": {"kp": 0.6}, "planner": {"rule": "paper"}}}))
    (tmp_path / "c.toml").write_text('[pid]\nkp = 0.6\n[planner]\nrule = "paper"\n')
    for name in ("c.json", "c.toml"):
        done = _node(["--config", str(tmp_path / name), "--check-config"], tmp_path)
        assert done.returncode == 0, done.stderr
        assert json.loads(done.stdout) == want


def test_live_run_with_a_malformed_config_stops_everything(ros: None, tmp_path: Path) -> None:
    bag = tmp_path / "bad.bag"
    with pytest.raises(LiveError) as err:
        live_test("paper-case-1", 5.0, bag, config={"pid": {"kp": -1.0}}, timeout_s=60.0)
    text = str(err.value)
    assert "the heading node exited with status 2" in text
    assert "'pid.kp': must be >= 0" in text
    assert not bag.exists() and not Path(str(bag) + ".active").exists()  # a failed run leaves no bag
    # (the autouse fixture checks that no master, recorder or node is left running)


def test_a_run_past_its_wall_time_bound_is_stopped(ros: None, tmp_path: Path) -> None:
    bag = tmp_path / "long.bag"
    # The bound is over the whole run: on a loaded machine it may already end the start-up
    # steps, so any step may be the one it stops (the 3600 s scenario cannot finish in it).
    with pytest.raises(LiveError, match=r"(wall-time bound|gave up after)"):
        live_test("paper-case-1", 3600.0, bag, timeout_s=12.0)
    assert not bag.exists() and not Path(str(bag) + ".active").exists()
    # (the autouse fixture checks that the master, recorder and both nodes were stopped)


def test_generated_types_have_catkins_md5sums(ros: None) -> None:
    code = (
        "import json; from uuvlab.onboard.ros1_node import message_classes; "
        "print(json.dumps({k: [v._type, v._md5sum] for k, v in message_classes().items()}))"
    )
    done = subprocess.run(
        [SYSTEM_PYTHON, "-c", code],
        env={**os.environ, "PYTHONPATH": REPO_ROOT},
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    got = json.loads(done.stdout)
    assert set(got) == {"GroundTruth", "Heading", "HeadingPlan", "ThrusterCommand", "YawControl"}
    store = typestore("ros1")
    for name, (rostype, md5) in got.items():
        # rosbags computes the md5 on its own, from the same .msg text: the two must agree.
        assert rostype == f"uuv_msgs/{name}"
        assert md5 == store.generate_msgdef(f"uuv_msgs/msg/{name}", ros_version=1)[1], name


def test_node_imports_only_stdlib_ros_and_onboard() -> None:
    allowed_third_party = {"rospy", "genpy", "std_msgs", "sensor_msgs"}
    tree = ast.parse(NODE.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            names = [node.module or ""]
            if node.level:
                names = ["uuvlab.onboard"]
        else:
            continue
        for name in names:
            top = name.split(".")[0]
            ok = top in sys.stdlib_module_names or top in allowed_third_party or name.startswith("uuvlab.onboard")
            assert ok, f"ros1_node imports {name}"


def test_both_nodes_import_under_the_system_python(ros: None) -> None:
    code = (
        "import sys, json; import uuvlab.onboard.ros1_node; a = sorted(m for m in sys.modules if m.startswith('uuvlab')); "
        "import uuvlab.live.ros_vehicle; "
        "print(json.dumps([a, sorted(m.split('.')[0] for m in sys.modules)]))"
    )
    done = subprocess.run(
        [SYSTEM_PYTHON, "-c", code],
        env={**os.environ, "PYTHONPATH": REPO_ROOT},
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    node_mods, all_tops = json.loads(done.stdout)
    assert all(m == "uuvlab" or m.startswith("uuvlab.onboard") for m in node_mods), node_mods
    # The vehicle node pulls in the simulator and the contract, never the venv's heavy libraries.
    for heavy in ("pandas", "rosbags", "mcap", "pyarrow", "duckdb"):
        assert heavy not in all_tops


def test_cli_refuses_bad_outputs_without_starting_anything(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    taken = tmp_path / "taken.bag"
    taken.write_bytes(b"mine")
    assert cli_main(["live-test", "--scenario", "paper-case-1", "--duration", "5", "--out", str(taken)]) == 2
    assert "exists already" in capsys.readouterr().err
    assert taken.read_bytes() == b"mine"
    assert (
        cli_main(["live-test", "--scenario", "paper-case-1", "--duration", "5", "--out", str(tmp_path / "x.mcap")]) == 2
    )
    assert "name ending in .bag" in capsys.readouterr().err
    assert cli_main(["live-test", "--scenario", "nope", "--duration", "5", "--out", str(tmp_path / "x.bag")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown scenario 'nope'" in err
    assert not (tmp_path / "x.bag").exists()


def test_without_rospy_the_entry_point_says_so(capsys: pytest.CaptureFixture[str]) -> None:
    if importlib.util.find_spec("rospy") is not None:
        pytest.skip("rospy is importable here; the node would try to connect")
    from uuvlab.onboard.ros1_node import main

    assert main([]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "rospy is not importable" in err and "python3-rospy" in err


@pytest.mark.parametrize(
    "text, problem",
    [
        ("bow_left@x:3", "expected START:END"),
        ("bow_left@5:3", "need 0 <= START < END"),
        ("@3:5", "expected PROBES@START:END"),
        ("bow_leftt@3:5", "unknown probe 'bow_leftt'"),
        ("bow_left,stern_left", "expected PROBES@START:END"),
    ],
)
def test_malformed_fault_windows_are_refused(text: str, problem: str) -> None:
    from uuvlab.live.vehicle_args import parse_probe_silence
    from uuvlab.sim.errors import ScenarioError

    with pytest.raises(ScenarioError, match=problem):
        parse_probe_silence(text)


def test_fault_windows_parse() -> None:
    from uuvlab.live.vehicle_args import parse_probe_silence, parse_window

    assert parse_probe_silence("bow_left, stern_left@3:6.5") == (("bow_left", "stern_left"), (3.0, 6.5))
    assert parse_window("13:15", "--compass-silence") == (13.0, 15.0)
    assert parse_window("13", "--compass-silence") == (13.0, float("inf"))  # silent to the end
