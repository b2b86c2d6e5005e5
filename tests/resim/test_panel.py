"""The Replay page's closed-loop what-if panel (AppTest, paper/case-1.bag): the credibility verdict
comes before the numbers, the three Table 6 rows are resim()'s, the ensemble adds the band, and
the figures overlay the three runs."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from streamlit.testing.v1 import AppTest

from uuvlab.logs import open_log, sha256_of
from uuvlab.metrics.format import fmt_value
from uuvlab.resim import resim

REPO = Path(__file__).resolve().parents[2]
APP = REPO / "app" / "streamlit_app.py"
CASE1 = REPO / "datasets" / "paper" / "case-1.bag"
SHA = sha256_of(CASE1)


@pytest.fixture
def workspace_env(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    ws = tmp_path / "ws"
    monkeypatch.setenv("UUVLAB_WORKSPACE", str(ws))
    monkeypatch.setenv("UUVLAB_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("UUVLAB_DATASETS", raising=False)
    return ws


def _replay_page_with_whatif(key: str, value: float) -> AppTest:
    at = AppTest.from_file(str(APP), default_timeout=180)
    at.run()
    at.sidebar.selectbox(key="log_sha").set_value(SHA).run()
    at.switch_page("views/replay.py").run()
    at.number_input(key=f"wi_{key}_{SHA}").set_value(value)
    at.button[0].click().run()  # the what-if form's submit button
    assert not at.exception
    return at


def _table6(at: AppTest) -> Any:
    for d in at.dataframe:
        df = getattr(d.value, "data", d.value)
        if "max |e| (deg)" in getattr(df, "columns", []):
            return df
    raise AssertionError("no Table 6 on the page")


def _walk(node: Any, out: list[Any]) -> list[Any]:
    """Every element under ``node`` in page order (blocks and columns opened)."""
    for child in getattr(node, "children", {}).values():
        out.append(child)
        _walk(child, out)
    return out


def test_panel_shows_the_verdict_first_then_resims_three_rows_and_the_overlays(workspace_env: Path) -> None:
    at = _replay_page_with_whatif("pid.kp", 0.8)
    verdicts = [s.value for s in at.success if s.value.startswith("Credibility: **EXACT**")]
    assert verdicts, [s.value for s in at.success]
    table = _table6(at)
    want = resim(open_log(CASE1, cache=False), {"pid.kp": 0.8}).table6()
    assert list(table["run"])[:3] == ["recorded", "baseline (recorded config, re-simulated)", "what-if"]
    for row, key in zip(table.to_dict(orient="records"), ("recorded", "baseline", "whatif")):
        for col, fig in (("max |e| (deg)", "max_abs_deviation_deg"), ("std e (deg)", "std_deviation_deg")):
            assert fmt_value(row[col]) == fmt_value(want[key][fig])
    # the verdict comes before the numbers, and the panel after the open-loop replay's own table
    els = _walk(at.main, [])
    verdict_at = next(i for i, e in enumerate(els) if str(getattr(e, "value", "")).startswith("Credibility: **"))
    table_at = next(
        i
        for i, e in enumerate(els)
        if type(e).__name__ == "Dataframe" and "max |e| (deg)" in list(getattr(e.value, "data", e.value).columns)
    )
    assert verdict_at < table_at
    charts = [e for e in els if type(e.proto).__name__ == "PlotlyChart" and "resim_" in e.proto.id]
    assert len(charts) == 5  # heading, deviation, alpha3, lateral offset, path
    assert any("PID gains cannot change" in i.value for i in at.info)
    # the effect, what-if - baseline, per figure, as resim() gives it, with whether it is told from zero
    effect = next(
        getattr(d.value, "data", d.value) for d in at.dataframe if "effect (deg)" in getattr(d.value, "data", d.value)
    )
    full = resim(open_log(CASE1, cache=False), {"pid.kp": 0.8})
    for row, fig in zip(
        effect.to_dict(orient="records"), ("max_abs_deviation_deg", "mean_deviation_deg", "std_deviation_deg")
    ):
        assert fmt_value(row["effect (deg)"]) == fmt_value(want["whatif"][fig] - want["baseline"][fig])
        assert row["distinguishable from zero"] == ("yes" if full.distinguishable[fig] else "no")


def test_ensemble_adds_the_band_rows(workspace_env: Path) -> None:
    at = _replay_page_with_whatif("planner.planning_distance_m", 5.0)
    at.number_input(key=f"resim_ensemble_{SHA}").set_value(2).run()
    assert not at.exception
    runs = list(_table6(at)["run"])
    assert runs[-2:] == ["band low (ensemble of 2)", "band high (ensemble of 2)"]


def test_a_refused_what_if_is_its_one_line_not_a_traceback(workspace_env: Path, tmp_path: Path) -> None:
    # A run at constant heading, without its scenario or ground truth: the heading never moves, so the
    # vehicle cannot be identified and resim refuses (issue 23); the page shows that one line.
    from uuvlab.logs.writers import write_log
    from uuvlab.sim import simulate
    from uuvlab.sim.scenarios import Scenario
    from uuvlab.workspace import Workspace

    from .conftest import without_scenario

    steady = Scenario(
        "steady", "constant heading on the axis, no noise", mode="paper", duration_s=30.0,
        legs=((160.0, 0.0),), initial_heading_deg=0.0, target_heading_deg=0.0,
    )  # fmt: skip
    records = [r for r in without_scenario(list(simulate(steady).records)) if not r.topic.startswith("/sim/")]
    entry = Workspace(workspace_env).register(write_log(records, tmp_path / "steady.mcap", "mcap"))
    at = AppTest.from_file(str(APP), default_timeout=180)
    at.run()
    at.sidebar.selectbox(key="log_sha").set_value(entry.sha256).run()
    at.switch_page("views/replay.py").run()
    at.number_input(key=f"wi_pid.kp_{entry.sha256}").set_value(0.8)
    at.button[0].click().run()
    assert not at.exception, at.exception
    refusals = [e.value for e in at.error if e.value.startswith("No closed-loop what-if:")]
    assert len(refusals) == 1 and "cannot be identified" in refusals[0], [e.value for e in at.error]
