"""Issue 17, "numbers that say what they mean" on the Replay and Mission pages (AppTest, case-1.bag)."""

from __future__ import annotations

import json

from streamlit.testing.v1 import AppTest

from uuvlab.logs import open_log, sha256_of
from uuvlab.metrics.format import fmt_value
from uuvlab.replay.api import replay

from .conftest import APP, DATASETS

CASE1 = DATASETS / "paper" / "case-1.bag"
SHA = sha256_of(CASE1)


def _page(page: str) -> AppTest:
    """The app on ``page`` with case-1.bag selected in the sidebar."""
    at = AppTest.from_file(str(APP), default_timeout=120)
    at.run()
    at.sidebar.selectbox(key="log_sha").set_value(SHA).run()
    at.switch_page(page).run()
    assert not at.exception
    return at


def _whatif(at: AppTest, key: str, value: float) -> None:
    """Submit the what-if form with one changed setting."""
    at.number_input(key=f"wi_{key}_{SHA}").set_value(value)
    at.button[0].click().run()  # the form's submit button
    assert not at.exception


def _frame(at: AppTest, column: str):
    """The first dataframe shown with ``column`` (a Styler's frame)."""
    for d in at.dataframe:
        df = getattr(d.value, "data", d.value)
        if column in getattr(df, "columns", []):
            return d, df
    raise AssertionError(f"no table with {column!r}")


def _texts(at: AppTest) -> str:
    return "\n".join(str(e.value) for kind in ("markdown", "caption", "info", "error") for e in getattr(at, kind))


def test_replay_diverged_signals_first_by_divergence_time(workspace_env):
    at = _page("views/replay.py")
    _whatif(at, "planner.planning_distance_m", 5.0)
    log = open_log(CASE1)
    want = replay(log, overrides={"planner.planning_distance_m": 5.0})
    diverged = sorted((s for s in want.signals if s.first_divergence is not None), key=lambda s: s.first_divergence.t_s)
    order = [s.name for s in diverged] + [s.name for s in want.signals if s.first_divergence is None]
    _, per = _frame(at, "rms_diff")
    assert list(per["signal"]) == order and not order[0].startswith("plan.heading")
    # the first divergence from the log's start, the raw ns stamp only in a smaller caption
    d = want.first_divergence
    text = _texts(at)
    first = next(m.value for m in at.markdown if m.value.startswith("First divergence"))
    assert f"t = {fmt_value(d.t_s)} s" in first and "from the log's start" in first
    assert str(d.stamp_ns) not in first and " ns" not in first
    assert f"at t = {fmt_value((d.stamp_ns - log.meta.start_ns) / 1e9)} s" in first
    assert any(str(d.stamp_ns) in c.value for c in at.caption)
    assert "open-loop" in text and "PID gains cannot change" not in text


def test_replay_config_table_fits_with_its_changed_column(workspace_env):
    at = _page("views/replay.py")
    table, df = _frame(at, "changed")
    assert list(df.columns) == ["key", "recorded", "used", "changed"]
    widths = {c: json.loads(table.proto.columns).get(c, {}).get("width") for c in df.columns}
    assert widths == {"key": "medium", "recorded": "small", "used": "small", "changed": "small"}


def test_replay_gains_only_whatif_says_why_commanded_heading_is_unchanged(workspace_env):
    at = _page("views/replay.py")
    _whatif(at, "pid.kp", 0.9)
    assert at.error and "pid.kp = 0.9" in at.error[0].value
    assert any("PID gains cannot change the planner's commanded heading" in i.value for i in at.info)


def test_slider_bounded_by_the_log_duration_on_both_pages(workspace_env):
    duration = open_log(CASE1).meta.duration_s
    for page in ("views/mission.py", "views/replay.py"):
        at = _page(page)
        assert at.slider[0].max == duration and at.slider[0].value[1] == duration


def test_mission_settling_says_not_settled_when_there_is_none(workspace_env, monkeypatch):
    import streamlit as st

    import uuvlab.metrics.score as score

    monkeypatch.setattr(score, "settle_time", lambda *a, **k: None)  # a heading that never settles
    st.cache_resource.clear()  # the page's scores are cached resources
    try:
        at = _page("views/mission.py")
        caption = next(c.value for c in at.caption if "Settling time" in c.value)
    finally:
        st.cache_resource.clear()  # no unsettled score left for the other tests
    assert "Settling time not settled;" in caption and "Settling time -" not in caption


def test_replay_numbers_through_the_one_formatter(workspace_env):
    from streamlit.dataframe_util import convert_arrow_bytes_to_pandas_df

    at = _page("views/replay.py")
    _whatif(at, "planner.planning_distance_m", 5.0)
    table, per = _frame(at, "rms_diff")
    shown = convert_arrow_bytes_to_pandas_df(table.proto.arrow_data.styler.display_values)  # the cells as drawn
    cols = ["max_abs_diff", "rms_diff", "first_divergence_t_s"]
    assert [list(shown[c]) for c in cols] == [[fmt_value(v) for v in per[c]] for c in cols]
    assert fmt_value(per["rms_diff"].iloc[0]).count(".") == 1 and len(fmt_value(1.23456).split(".")[1]) == 3
