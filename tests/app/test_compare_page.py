"""The Compare runs page in AppTest: three dataset runs in each alignment mode, Table 6 as `uuvlab score`
prints it, the settings that differ, the log issues, runs that cannot be aligned named."""

from __future__ import annotations

import pytest
from streamlit.testing.v1 import AppTest

from uuvlab.logs import sha256_of

from .conftest import APP, DATASETS, cli_table6

CASE1 = DATASETS / "paper" / "case-1.bag"
BEND = DATASETS / "pool-campaign" / "13-bend.mcap"
DEAD = DATASETS / "pool-campaign" / "08-dead-probe.mcap"
RUNS = (CASE1, BEND, DEAD)


@pytest.fixture(scope="module")
def expected(tmp_path_factory):
    """Table 6 of each run as the CLI prints it (an independent process)."""
    tmp = tmp_path_factory.mktemp("cli")
    return {p.name: cli_table6(p, tmp) for p in RUNS}


def _compare_page() -> AppTest:
    at = AppTest.from_file(str(APP), default_timeout=180)
    at.run()
    at.switch_page("views/compare.py").run()
    assert not at.exception, at.exception
    at.multiselect(key="cmp_runs").set_value([sha256_of(p) for p in RUNS]).run()
    assert not at.exception, at.exception
    return at


def _figure(at: AppTest) -> dict:
    import json

    (chart,) = at.get("plotly_chart")
    return json.loads(chart.proto.spec)


def _xs(trace: dict) -> list[float]:
    """A trace's x values, as plain numbers or plotly's typed array (base64 of float32)."""
    import base64

    import numpy as np

    x = trace["x"]
    if isinstance(x, dict):
        return np.frombuffer(base64.b64decode(x["bdata"]), dtype=np.dtype(x["dtype"])).astype(float).tolist()
    return [float(v) for v in x]


def _drawn(fig: dict) -> set[str]:
    return {t["name"] for t in fig["data"] if t.get("showlegend")}


#: A column that only each of the page's tables has (Streamlit's AppTest sees no dataframe keys).
TABLES = {"cmp_table6": "max |e| (deg)", "cmp_diff": "setting", "cmp_issues": "code", "cmp_events": "kind"}


def _table(at: AppTest, key: str):
    return next(d.value for d in at.dataframe if TABLES[key] in d.value.columns)


def _warnings(at: AppTest) -> str:
    return "\n".join(str(w.value) for w in at.warning)


def test_three_runs_in_every_alignment_mode(workspace_env, expected):
    at = _compare_page()
    assert not at.error
    # Table 6: one row per run, the figures `uuvlab score` prints
    t6 = _table(at, "cmp_table6")
    assert len(t6) == 3
    for path, row in zip(RUNS, t6.to_dict("records")):
        want = expected[path.name]
        assert path.name in row["run"]
        assert (row["max |e| (deg)"], row["mean e (deg)"], row["std e (deg)"], row["result"]) == (
            want["max"],
            want["mean"],
            want["std"],
            want["result"],
        )
    fig = _figure(at)
    assert len(_drawn(fig)) == 3 and fig["layout"]["xaxis4"]["title"]["text"] == "time from start (s)"
    assert [b.proto.label for b in at.get("download_button")] == ["Download report (HTML)"]

    # the range slider cuts every trace to the chosen stretch of the aligned axis
    at.slider(key="cmp_range_time").set_value((10.0, 20.0)).run()
    assert not at.exception, at.exception
    for trace in _figure(at)["data"]:
        assert 10.0 - 1e-3 <= min(_xs(trace)) and max(_xs(trace)) <= 20.0 + 1e-3

    # time since arrival: every run arrives; each is shifted by its own arrival (Table 6's window start)
    at.radio(key="cmp_align").set_value("arrival").run()
    assert not at.exception, at.exception
    fig = _figure(at)
    assert fig["layout"]["xaxis4"]["title"]["text"] == "time since arrival within 2 deg (s)"
    assert len(_drawn(fig)) == 3
    origins = _table(at, "cmp_table6")["aligned at (s)"].tolist()
    assert all(o != "-" for o in origins)

    # station: the three are simulated runs, with ground truth
    at.radio(key="cmp_align").set_value("station").run()
    assert not at.exception, at.exception
    fig = _figure(at)
    assert fig["layout"]["xaxis4"]["title"]["text"] == "distance along the tunnel (m)" and len(_drawn(fig)) == 3

    # a mission event: only the bend changes its target; the other two are named, not drawn
    at.radio(key="cmp_align").set_value("event").run()
    assert not at.exception, at.exception
    fig = _figure(at)
    assert fig["layout"]["xaxis4"]["title"]["text"] == "time since first target change (s)"
    assert len(_drawn(fig)) == 1 and BEND.name in next(iter(_drawn(fig)))
    warn = _warnings(at)
    assert f"{CASE1.name} is not drawn: no first target change in this run." in warn
    assert "08-dead-probe.mcap is not drawn" in warn
    assert _table(at, "cmp_table6")["aligned at (s)"].tolist()[1] == "31.050"

    # planner status events: the dead probe's planner runs on one side (ONE_SIDE) from its first plan
    at.selectbox(key="cmp_event").set_value("status").run()
    assert not at.exception, at.exception
    assert len(_drawn(_figure(at))) == 1 and DEAD.name in next(iter(_drawn(_figure(at))))


def test_settings_that_differ_issues_and_events(workspace_env):
    at = _compare_page()
    diff = _table(at, "cmp_diff")
    rows = {r["setting"]: r for r in diff.to_dict("records")}
    # case 1 of the paper cruises at 20 N with probes on the hull's axis; the pool campaign at 40 N, 0.17 m
    assert set(rows) == {"cruise_surge_n", "planner.probe_lateral_offset_m"}
    names = [c for c in diff.columns if c != "setting"]
    assert [rows["cruise_surge_n"][n] for n in names] == ["20", "40", "40"]
    issues = _table(at, "cmp_issues")
    assert issues.to_dict("records") == [
        {"run": names[2], "code": "signal-missing", "topic": "", "message": "ranges stern_left"}
    ]
    events = _table(at, "cmp_events")
    bend_targets = events[(events["run"] == names[1]) & (events["kind"] == "target")]
    assert bend_targets["start_s"].iloc[0] == pytest.approx(31.05)
    assert set(events[events["run"] == names[2]]["label"]) >= {"ONE_SIDE", "evaluation window"}
    # the event markers are shapes with one legend entry per kind
    shapes = _figure(at)["layout"]["shapes"]
    legends = [s["name"] for s in shapes if s.get("showlegend")]
    assert "target change" in legends and "planner ONE_SIDE / NO_WALLS" in legends


def test_fewer_than_two_runs_asks_for_more(workspace_env):
    at = AppTest.from_file(str(APP), default_timeout=180)
    at.run()
    at.switch_page("views/compare.py").run()
    assert not at.exception
    at.multiselect(key="cmp_runs").set_value([sha256_of(CASE1)]).run()
    assert "Pick two or more runs to compare them." in [i.value for i in at.info]
    assert not at.get("plotly_chart")


def test_runs_picked_from_a_scored_campaign(workspace_env):
    import subprocess
    import sys

    from uuvlab.campaign.store import DEFAULT_DB

    db = workspace_env / DEFAULT_DB
    db.parent.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-m", "uuvlab.cli", "score", str(DATASETS / "paper"), "--db", str(db), "--workers", "0"]
    subprocess.run([*cmd, "--quiet"], check=True, capture_output=True, timeout=300)
    at = AppTest.from_file(str(APP), default_timeout=180)
    at.run()
    at.switch_page("views/compare.py").run()
    at.radio(key="cmp_source").set_value("A campaign in the database").run()
    assert not at.exception, at.exception
    assert at.selectbox(key="cmp_campaign").value == "paper"
    at.multiselect(key="cmp_campaign_runs").set_value(["case-1.bag", "case-2.mcap", "case-3"]).run()
    assert not at.exception, at.exception
    assert not at.error
    t6 = _table(at, "cmp_table6")
    assert len(t6) == 3 and t6["result"].tolist() == ["PASS", "PASS", "PASS"]  # campaign.toml expects all three to pass
    assert len(_drawn(_figure(at))) == 3


def _event_shapes(fig: dict, kind: str | None = None) -> list[dict]:
    group = f"event-{kind}" if kind else "event-"
    return [s for s in fig["layout"].get("shapes", []) if str(s.get("legendgroup", "")).startswith(group)]


def _time_axes(fig: dict) -> bool:
    titles = [v.get("title", {}).get("text", "") for k, v in fig["layout"].items() if k.startswith("xaxis")]
    return any(str(t).startswith("time") for t in titles)


def _page_figures(path, page: str) -> list[dict]:
    import json

    at = AppTest.from_file(str(APP), default_timeout=180)
    at.run()
    at.sidebar.selectbox(key="log_sha").set_value(sha256_of(path)).run()
    at.switch_page(page).run()
    assert not at.exception, at.exception
    assert not at.error, [e.value for e in at.error]
    return [json.loads(c.proto.spec) for c in at.get("plotly_chart")]


def test_mission_page_plots_carry_the_runs_events(workspace_env):
    figs = _page_figures(BEND, "views/mission.py")
    with_targets = [f for f in figs if _event_shapes(f, "target")]
    assert with_targets
    # the bend's target steps from 0 to 5 deg at 31.05 s first (its /heading/target topic)
    assert min(s["x0"] for s in _event_shapes(with_targets[0], "target")) == pytest.approx(31.05)
    # events only where x is time (not on the path along the tunnel)
    assert all(_time_axes(f) for f in figs if _event_shapes(f))
    assert any(not _time_axes(f) for f in figs)


def test_replay_page_overlays_carry_the_runs_events(workspace_env):
    figs = _page_figures(DEAD, "views/replay.py")
    overlays = [f for f in figs if _time_axes(f)]
    assert overlays
    # the dead probe's planner runs on one side from its first plan: one ONE_SIDE span on every overlay
    for f in overlays:
        spans = _event_shapes(f, "status")
        assert len(spans) == 1 and spans[0]["type"] == "rect"


def test_replay_overlays_mark_the_first_divergence_of_a_what_if(workspace_env):
    import json

    from uuvlab.logs import open_log
    from uuvlab.replay.api import replay

    at = AppTest.from_file(str(APP), default_timeout=180)
    at.run()
    sha = sha256_of(CASE1)
    at.sidebar.selectbox(key="log_sha").set_value(sha).run()
    at.switch_page("views/replay.py").run()
    at.number_input(key=f"wi_pid.kp_{sha}").set_value(0.6)
    at.button[0].click().run()  # the what-if form's submit button
    assert not at.exception, at.exception
    figs = [json.loads(c.proto.spec) for c in at.get("plotly_chart")]
    marks = [s for f in figs if _time_axes(f) for s in _event_shapes(f, "divergence")]
    # the same what-if through the library (an independent replay): where the commands first part
    want = replay(open_log(CASE1), overrides={"pid.kp": 0.6}).first_divergence
    assert marks and all(m["x0"] == pytest.approx(want.t_s) for m in marks)
    assert marks[0]["name"] == "first divergence (1)"


def test_an_ardusub_log_beside_a_dataset_run(workspace_env):
    from uuvlab.workspace import Workspace

    bin_log = DATASETS.parent / "tests" / "data" / "ardusub" / "small.BIN"
    Workspace(workspace_env).register(bin_log, source="upload")
    at = AppTest.from_file(str(APP), default_timeout=180)
    at.run()
    at.switch_page("views/compare.py").run()
    at.multiselect(key="cmp_runs").set_value([sha256_of(CASE1), sha256_of(bin_log)]).run()
    assert not at.exception, at.exception
    assert not at.error
    names = list(_table(at, "cmp_table6")["run"])
    assert len(names) == 2 and len(_drawn(_figure(at))) == 2
    # its ArduPilot parameters (PARM) against case 1's controller config: each lacks the other's settings
    rows = {r["setting"]: r for r in _table(at, "cmp_diff").to_dict("records")}
    assert rows["ACRO_EXPO"][names[0]] == "(not set)" and rows["ACRO_EXPO"][names[1]] == "0.3"
    assert rows["pid.kp"][names[0]] == "0.53" and rows["pid.kp"][names[1]] == "(not set)"
    events = _table(at, "cmp_events")
    assert "MANUAL" in set(events[(events["run"] == names[1]) & (events["kind"] == "mode")]["label"])


def test_a_log_without_vehicle_signals_is_one_line_and_the_others_are_compared(workspace_env):
    from uuvlab.workspace import Workspace

    foreign = DATASETS.parent / "tests" / "data" / "public" / "test.bag"  # a third-party bag: no compass, no target
    Workspace(workspace_env).register(foreign, source="upload")
    at = AppTest.from_file(str(APP), default_timeout=180)
    at.run()
    at.switch_page("views/compare.py").run()
    at.multiselect(key="cmp_runs").set_value([sha256_of(CASE1), sha256_of(BEND), sha256_of(foreign)]).run()
    assert not at.exception, at.exception
    errors = [e.value for e in at.error]
    assert len(errors) == 1 and errors[0].startswith("upload: test.bag cannot be compared: ")
    assert "Traceback" not in errors[0] and "internal error" not in errors[0]
    assert len(_table(at, "cmp_table6")) == 2 and len(_drawn(_figure(at))) == 2
