"""The settings views (issue 14): the Mission page lists a log's settings, the Campaign page's
comparison the settings that differ between its two campaigns.

Expectations are read independently of uuvlab's readers: ArduPilot parameters with
pymavlink, a uuvlab log's /uuvlab/config with rosbags (tests/campaign/test_diff.py's reader).
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import pandas as pd
from pymavlink import DFReader
from streamlit.testing.v1 import AppTest

from tests.campaign.test_diff import _pymavlink_params, _recorded_controller
from uuvlab.cli import main
from uuvlab.workspace import Workspace

from .conftest import APP, DATASETS, REPO

BIN = REPO / "tests" / "data" / "ardusub" / "small.BIN"
CASE1 = DATASETS / "paper" / "case-1.bag"
POOL_CASE1 = DATASETS / "pool-campaign" / "01-case1-left.bag"


def _shown(v: Any) -> str:
    """A value as a person reads it: floats to 6 significant digits (written here, not imported)."""
    return format(v, ".6g") if isinstance(v, float) else str(v)


def _mission(ws: Path, path: Path) -> AppTest:
    entry = Workspace(ws).register(path)
    at = AppTest.from_file(str(APP), default_timeout=180)
    at.run()
    at.sidebar.selectbox(key="log_sha").set_value(entry.sha256).run()
    at.switch_page("views/mission.py").run()
    assert not at.exception, at.exception
    assert not any(list(d.value.columns) == ["setting", "value"] for d in at.dataframe)  # read once opened
    at.session_state["mission_settings_open"] = True  # the user opens the expander
    at.run()
    assert not at.exception, at.exception
    assert not at.error, [e.value for e in at.error]
    return at


def _frame(at: AppTest, columns: list[str]) -> pd.DataFrame:
    """The one table of the page with these columns (AppTest does not expose an element's key)."""
    hits = [d.value for d in at.dataframe if list(d.value.columns) == columns]
    assert len(hits) == 1, f"{len(hits)} tables with columns {columns}"
    return hits[0]


def test_mission_page_lists_the_parameters_of_an_ardusub_log(workspace_env: Path) -> None:
    at = _mission(workspace_env, BIN)
    want: dict[str, float] = {}
    r = DFReader.DFReader_binary(str(BIN))
    while (m := r.recv_match(type="PARM")) is not None:
        want[m.Name] = float(m.Value)  # the last value of each, as the log leaves it
    frame = _frame(at, ["setting", "value"])
    got = dict(zip(frame["setting"], frame["value"]))
    assert set(got) == set(want) | {"firmware"} and len(want) > 50
    assert got["firmware"] == "ArduSub V4.1.0 (89639005)"
    for name in (
        "ATC_ANG_YAW_P",
        "PILOT_SPEED_UP",
        "JS_GAIN_DEFAULT",
        "SURFACE_DEPTH",
        sorted(want)[0],
        sorted(want)[-1],
    ):
        assert got[name] == _shown(want[name]), name
    assert got["ATC_ANG_YAW_P"] == "6"
    assert any(f"{len(want) + 1} settings, the ArduPilot parameters" in c.value for c in at.caption)


def test_mission_page_lists_the_controller_config_of_a_dataset_log(workspace_env: Path) -> None:
    at = _mission(workspace_env, CASE1)
    # a setting recorded as null (no output limit, no initial target) is not listed: nothing is set
    want = {k: v for k, v in _recorded_controller(CASE1).items() if v is not None}
    assert "pid.kp" in want and len(want) > 10
    frame = _frame(at, ["setting", "value"])
    got = dict(zip(frame["setting"], frame["value"]))
    assert list(frame["setting"]) == sorted(want)
    assert got == {k: _shown(v) for k, v in want.items()}


def test_campaign_page_lists_the_settings_that_differ_between_two_campaigns(
    workspace_env: Path, tmp_path: Path
) -> None:
    """Two campaigns of the same run (run.bag) recorded with different controller configs: the paper's
    case 1 and the pool campaign's case 1 (cruise thrust, probe offset), scored with the real CLI."""
    workspace_env.mkdir(parents=True)
    db = workspace_env / "uuvlab.duckdb"
    sources = {"paper-config": CASE1, "pool-config": POOL_CASE1}
    for name, src in sources.items():
        folder = tmp_path / name
        folder.mkdir()
        shutil.copy(src, folder / "run.bag")
        assert main(["score", str(folder), "--db", str(db), "--campaign", name, "--workers", "0", "--quiet"]) == 0
    a, b = (_recorded_controller(p) for p in sources.values())
    want = {k: (_shown(a[k]), _shown(b[k])) for k in set(a) | set(b) if a.get(k) != b.get(k)}
    assert "cruise_surge_n" in want  # the two logs do differ

    at = AppTest.from_file(str(APP), default_timeout=180)
    at.run()
    at.switch_page("views/campaign.py").run()
    at.selectbox(key="cmp_a").set_value("paper-config").run()
    at.selectbox(key="cmp_b").set_value("pool-config").run()
    assert not at.exception, at.exception
    assert not any("setting" in d.value.columns for d in at.dataframe)  # read once opened
    at.session_state["cmp_settings_open"] = True  # the user opens the expander
    at.run()
    assert not at.exception, at.exception
    assert not at.error, [e.value for e in at.error]
    frame = _frame(at, ["setting", "paper-config", "pool-config"])
    got = {r["setting"]: (r["paper-config"], r["pool-config"]) for r in frame.to_dict("records")}
    assert got == want, got
    assert any(f"{len(want)} settings differ" in m.value for m in at.markdown)


def _two_logs(app: str, a: str, b: str) -> None:
    """A page of one call: the settings that differ between the logs ``a`` and ``b``."""
    import sys

    sys.path.insert(0, app)  # where the dashboard's pages import appkit and views from
    from views.settings import settings_diff_table

    settings_diff_table(a, b, key="two_logs")


def test_settings_diff_table_of_two_logs_lists_their_parameter_differences(workspace_env: Path) -> None:
    tlog = REPO / "tests" / "data" / "ardusub" / "small.tlog"
    at = AppTest.from_function(_two_logs, args=(str(APP.parent), str(BIN), str(tlog)), default_timeout=180)
    at.run()
    at.session_state["two_logs_open"] = True
    at.run()
    assert not at.exception, at.exception
    assert not at.error, [e.value for e in at.error]
    a, b = _pymavlink_params()
    unset = "(not set)"
    want = {
        k: (_shown(a[k]) if k in a else unset, _shown(b[k]) if k in b else unset)
        for k in a.keys() | b.keys()
        if a.get(k) != b.get(k)
    }
    want["firmware"] = ("ArduSub V4.1.0 (89639005)", "ArduSub V4.1.1 BETA5 (66c674c1)")
    frame = _frame(at, ["setting", str(BIN), str(tlog)])
    got = {r["setting"]: (r[str(BIN)], r[str(tlog)]) for r in frame.to_dict("records")}
    assert got == want
    assert got["ATC_ANG_YAW_P"] == ("6", "10")
