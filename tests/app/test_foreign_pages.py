"""A log with a compass heading and a target only (no sonar, no recorded commands, no config) on every page.

Issue 14's "what a user sees": each page says what it can show and shows it, with no
empty figure and no caption of the paper on a log that is not one of uuvlab's own
runs. The log is a simulated run cut down to /compass/heading and /heading/target,
written with uuvlab's MCAP writer in tmp_path.
"""

from __future__ import annotations

import json

import pytest
from streamlit.testing.v1 import AppTest

from uuvlab.logs.writers import write_log
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario

from .conftest import APP

#: the Mission page's tabs below its main figure (app/views/mission.py MORE)
MORE = ("Deviation histogram", "Probe ranges", "Thrusts", "Path in the tunnel")

KEPT = {"/compass/heading", "/heading/target"}


@pytest.fixture
def heading_only(tmp_path, monkeypatch, workspace_env):
    run = simulate(get_scenario("pool-case-1"), duration_s=20.0)
    folder = tmp_path / "datasets" / "foreign"
    folder.mkdir(parents=True)
    path = write_log([r for r in run.records if r.topic in KEPT], folder / "heading-only.mcap", "mcap")
    monkeypatch.setenv("UUVLAB_DATASETS", str(tmp_path / "datasets"))
    return path


def _charts(at: AppTest) -> dict[str, dict]:
    return {c.key: json.loads(c.proto.spec) for c in at.get("plotly_chart")}


def _points(fig: dict) -> list[int]:
    """Points per trace (typed arrays carry their length in bdata: decode to count)."""
    import base64

    import numpy as np

    out = []
    for tr in fig["data"]:
        x = tr.get("x", [])
        n = (
            np.frombuffer(base64.b64decode(x["bdata"]), dtype=np.dtype(x["dtype"])).size
            if isinstance(x, dict)
            else len(x)
        )
        out.append(n)
    return out


def _texts(at: AppTest) -> str:
    kinds = ("markdown", "caption", "info", "warning", "error", "subheader")
    return "\n".join(str(e.value) for k in kinds for e in getattr(at, k))


def test_mission_shows_what_it_can_and_says_what_is_missing(heading_only):
    at = AppTest.from_file(str(APP), default_timeout=120)
    at.run()
    at.switch_page("views/mission.py").run()
    assert not at.exception and not at.error, [e.value for e in at.error]
    assert {m.label for m in at.metric} >= {"max |e| (deg)", "mean e (deg)", "std e (deg)", "result"}
    text = _texts(at)
    for missing in ("alpha3 (no planner output", "probe ranges (no sonar)", "thrusts (no recorded thruster commands)"):
        assert missing in text, text
    assert "Paper (pool" not in text  # the paper's Table 6 only beside uuvlab's own runs
    seen = {}
    for tab in MORE:  # every tab the page offers, opened in turn
        at.session_state[next(k for k in at.session_state if str(k).startswith("mission_tabs_"))] = tab
        at.run()
        assert not at.exception
        seen.update(_charts(at))
    assert set(seen) == {"fig_timeline", "fig_histogram"}  # no tab for ranges, thrusts or the path
    rows = [a["text"] for a in seen["fig_timeline"]["layout"]["annotations"]]
    assert [r.split(" (")[0] for r in rows] == ["Heading vs target", "Heading deviation e_h"]
    for key, fig in seen.items():
        assert fig["data"] and all(n > 0 for n in _points(fig)), key  # no empty figure, no empty trace
        assert "Fig." not in json.dumps(fig["layout"]), key


def test_replay_says_what_it_can_compare(heading_only):
    at = AppTest.from_file(str(APP), default_timeout=120)
    at.run()
    at.switch_page("views/replay.py").run()
    assert not at.exception
    for key, fig in _charts(at).items():
        assert fig["data"] and all(n > 0 for n in _points(fig)), key
    text = _texts(at)
    # either one line saying why it cannot be replayed, or the verdict with what it could not compare
    assert at.error or "NOTHING_TO_COMPARE" in text or "Not drawn" in text, text
