"""``uuvlab diff A B``: the settings that differ between two logs or two campaigns (issue 14).

Expectations are read independently of uuvlab's readers: ArduPilot parameters
with pymavlink, a uuvlab log's /uuvlab/config with rosbags' AnyReader.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from pymavlink import DFReader, mavutil
from rosbags.highlevel import AnyReader

from tests.logs.test_ardupilot_files import att, dataflash_bytes, parm, rcou
from uuvlab.campaign.diff import diff_campaigns
from uuvlab.logs.settings import SettingsDiff, diff_logs

REPO = Path(__file__).resolve().parents[2]
BIN = REPO / "tests" / "data" / "ardusub" / "small.BIN"
TLOG = REPO / "tests" / "data" / "ardusub" / "small.tlog"
CASE1 = REPO / "datasets" / "paper" / "case-1.bag"
TEN_HZ = REPO / "datasets" / "pool-campaign" / "04-compass-10hz.mcap"


def uuvlab(*argv: str) -> subprocess.CompletedProcess[str]:
    code = "import sys; from uuvlab.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, cwd=REPO, timeout=300)


def _pymavlink_params() -> tuple[dict[str, float], dict[str, float]]:
    r = DFReader.DFReader_binary(str(BIN))
    a: dict[str, float] = {}
    while (m := r.recv_match(type="PARM")) is not None:
        a[m.Name] = float(m.Value)
    f = mavutil.mavlogfile(str(TLOG))
    b: dict[str, float] = {}
    while (m := f.recv_match(type="PARAM_VALUE")) is not None:
        b[m.param_id] = float(m.param_value)
    return a, b


def by_name_of(d: SettingsDiff) -> dict[str, tuple[object, object]]:
    return {x.name: (x.a, x.b) for x in d.differences}


def test_diff_of_the_ardusub_bin_and_tlog_lists_their_parameter_differences() -> None:
    a, b = _pymavlink_params()
    # the parameters that differ, and the firmware banners (each log's first text message)
    want = {k for k in set(a) | set(b) if a.get(k) != b.get(k)} | {"firmware"}
    d = diff_logs(BIN, TLOG)
    assert (d.a_kind, d.b_kind) == ("ArduPilot parameters", "ArduPilot parameters")
    assert {x.name for x in d.differences} == want and len(want) > 10
    assert d.same == len(set(a) & set(b)) - len(want & set(a) & set(b))
    assert by_name_of(d)["firmware"] == ("ArduSub V4.1.0 (89639005)", "ArduSub V4.1.1 BETA5 (66c674c1)")
    by_name = {x.name: (x.a, x.b) for x in d.differences}
    assert by_name["ATC_ANG_YAW_P"] == (a["ATC_ANG_YAW_P"], b["ATC_ANG_YAW_P"]) == (6.0, 10.0)
    only_tlog = sorted(set(b) - set(a))
    assert only_tlog and by_name[only_tlog[0]] == (None, b[only_tlog[0]])
    frame = d.to_pandas()
    assert list(frame.columns) == ["setting", "a", "b"] and len(frame) == len(want)
    assert json.loads(json.dumps(d.to_dict()))["differences"][0]["name"] == sorted(want)[0]

    done = uuvlab("diff", str(BIN), str(TLOG))
    assert done.returncode == 1, done.stderr
    assert any(line.split() == ["ATC_ANG_YAW_P", "6", "10"] for line in done.stdout.splitlines())
    assert f"{len(want)} setting(s) differ" in done.stdout
    assert any(
        line.split() == [only_tlog[0], "(missing)", _float32_text(b[only_tlog[0]])] for line in done.stdout.splitlines()
    )
    # float32 parameters at their shortest round-trip form (numpy's float32 repr), not the widened double's
    assert any(line.split() == ["ATC_RAT_PIT_D", "0.0036", "0.01"] for line in done.stdout.splitlines())
    assert "0.00359999994" not in done.stdout


def _float32_text(value: float) -> str:
    """A float32 parameter as numpy writes it at its shortest (``0.0036``; ``6`` for ``6.0``)."""
    text = np.format_float_positional(np.float32(value), trim="-")
    return text if len(text) < 16 else str(np.float32(value))


def _recorded_controller(path: Path) -> dict[str, object]:
    """The /uuvlab/config controller section, flattened, read with rosbags alone."""
    with AnyReader([path]) as reader:
        conn = [c for c in reader.connections if c.topic == "/uuvlab/config"]
        _, _, raw = next(reader.messages(connections=conn))
        doc = json.loads(reader.deserialize(raw, conn[0].msgtype).data)
    out: dict[str, object] = {}
    for k, v in doc["controller"].items():
        if isinstance(v, dict):
            out.update({f"{k}.{kk}": vv for kk, vv in v.items()})
        else:
            out[k] = v
    out["software_version"] = doc["software_version"]
    return out


def test_diff_of_two_dataset_logs_with_different_configs() -> None:
    a, b = _recorded_controller(CASE1), _recorded_controller(TEN_HZ)
    want = {k for k in set(a) | set(b) if a.get(k) != b.get(k)}
    assert want  # the two datasets do differ
    d = diff_logs(CASE1, TEN_HZ)
    assert d.a_kind == "controller config" and {x.name for x in d.differences} == want
    same = uuvlab("diff", str(CASE1), str(CASE1))
    assert same.returncode == 0 and "0 setting(s) differ" in same.stdout


def _bin(path: Path, yaw_p: float) -> Path:
    recs = [parm(1000, "ATC_ANG_YAW_P", yaw_p), parm(1100, "PILOT_SPEED", 0.5)]
    for k in range(50):
        t = 2_000_000 + k * 100_000
        recs += [att(t, 90.0, 90.5 if k % 2 else 89.5), rcou(t + 10, 1500, 1500, 1500, 1500)]
    path.write_bytes(dataflash_bytes(recs))
    return path


def test_diff_of_two_campaigns_in_the_store(tmp_path: Path) -> None:
    db = tmp_path / "r.duckdb"
    for name, gain in (("gain-low", 4.5), ("gain-high", 6.0)):
        folder = tmp_path / name
        folder.mkdir()
        _bin(folder / "run.BIN", gain)
        done = uuvlab("score", str(folder), "--db", str(db), "--workers", "0", "--quiet", "--campaign", name)
        assert done.returncode == 0, done.stdout + done.stderr
    d = diff_campaigns(db, "gain-low", "gain-high")
    assert [(x.name, x.a, x.b) for x in d.differences] == [("ATC_ANG_YAW_P", 4.5, 6.0)]
    assert d.same >= 3  # PILOT_SPEED and the two scoring keys
    done = uuvlab("diff", "gain-low", "gain-high", "--db", str(db))
    assert done.returncode == 1 and "ATC_ANG_YAW_P" in done.stdout


def test_diff_errors_are_one_line(tmp_path: Path) -> None:
    for argv in (
        ["diff", str(BIN), str(tmp_path / "nope.BIN")],
        ["diff", "no-such-a", "no-such-b", "--db", str(tmp_path / "none.duckdb")],
    ):
        done = uuvlab(*argv)
        lines = done.stderr.strip().splitlines()
        assert done.returncode == 2 and len(lines) == 1 and "Traceback" not in done.stderr, done.stderr


def test_diff_of_campaigns_scored_with_other_windows_names_the_window(tmp_path: Path) -> None:
    # The same log scored twice, once with its campaign.toml's window and once over the whole run:
    # the diff says which scoring setting differs, not only that the scoring hash does.
    db = tmp_path / "r.duckdb"
    for name, window in (("from-20", 'kind = "from"\nstart_s = 20.0\n'), ("whole", 'kind = "whole"\n')):
        folder = tmp_path / name
        folder.mkdir()
        (folder / CASE1.name).write_bytes(CASE1.read_bytes())
        (folder / "campaign.toml").write_text(f'name = "{name}"\n[window]\n{window}')
        done = uuvlab("score", str(folder), "--db", str(db), "--workers", "0", "--quiet")
        assert done.returncode == 0, done.stdout + done.stderr
    got = by_name_of(diff_campaigns(db, "from-20", "whole"))
    assert got["scoring.window.kind"] == ("from", "whole")
    assert got["scoring.window.start_s"][0] == 20.0
    assert "scoring.config_hash" in got
    assert not any(k.startswith("pid.") for k in got)  # the same log: its controller settings agree
