"""The Mission page on the two real ArduSub logs (issue 14): Table 6 as ``uuvlab score`` gives it,
and every figure with at least one trace holding points; no page exception."""

from __future__ import annotations

import base64
import json
from pathlib import Path

import numpy as np
import pytest
from streamlit.testing.v1 import AppTest

from uuvlab.logs.detect import LOG_SUFFIXES
from uuvlab.workspace import Workspace

from .conftest import APP, REPO, cli_table6

ARDUSUB = REPO / "tests" / "data" / "ardusub"


def _points(trace: dict) -> int:
    """How many points a plotly JSON trace draws (x as a list or a typed array)."""
    x = trace.get("x", trace.get("y"))
    if isinstance(x, dict):
        return len(base64.b64decode(x["bdata"])) // np.dtype(x["dtype"]).itemsize
    return len(x) if x is not None else 0


@pytest.mark.parametrize("name", ["small.BIN", "small.tlog"])
def test_mission_page_renders_an_ardusub_log(workspace_env: Path, tmp_path: Path, name: str) -> None:
    path = ARDUSUB / name
    entry = Workspace(workspace_env).register(path)
    at = AppTest.from_file(str(APP), default_timeout=180)
    at.run()
    assert not at.exception
    at.sidebar.selectbox(key="log_sha").set_value(entry.sha256).run()
    at.switch_page("views/mission.py").run()
    assert not at.exception, at.exception
    assert not at.error, [e.value for e in at.error]
    got = {m.label: m.value for m in at.metric}
    want = cli_table6(path, tmp_path)
    assert (got["max |e| (deg)"], got["mean e (deg)"], got["std e (deg)"]) == (want["max"], want["mean"], want["std"])
    captions = [str(c.value) for c in at.caption]
    if name == "small.BIN":  # its data fill the first 17 % of the log's time: the page says so (issue 23)
        want_note = "compass heading, thruster commands cover 0.1-23.7 s of the log's 135.6 s (17 %)"
        assert any(c.startswith(f"Time axis: {want_note}") for c in captions), captions
    # both logs were flown in MANUAL: the page says NOT EVALUATED and why, as the command line does
    assert got["result"] == want["result"] == "NOT EVALUATED"
    assert any("Not evaluated: no heading controller engaged" in str(w.value) for w in at.warning)
    charts = at.get("plotly_chart")
    assert charts, "no figure on the Mission page"
    for chart in charts:
        fig = json.loads(chart.proto.spec)
        title = fig["layout"].get("title", {}).get("text", "?")
        assert any(_points(tr) > 0 for tr in fig["data"]), f"{name}: empty figure {title!r}"


def test_logs_page_takes_an_uploaded_bin(workspace_env: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A DataFlash log uploaded as ``dive.bin``: its topics listed, format dataflash, no error."""
    monkeypatch.setenv("UUVLAB_DATASETS", str(tmp_path / "no-datasets"))
    at = AppTest.from_file(str(APP), default_timeout=180)
    at.run()
    at.file_uploader(key="uploads").set_value(
        ("dive.bin", (ARDUSUB / "small.BIN").read_bytes(), "application/octet-stream")
    )
    at.run()
    assert not at.exception and not at.error, [e.value for e in at.error]
    topics = at.table[0].value
    assert int(topics.loc["/ATT", "messages"]) == 237 and "/compass/heading" in topics.index
    assert "dataflash" in at.metric[0].value
    # the label names every ending the uploader takes (issue 23: it left out .BIN and .tlog)
    label = at.file_uploader(key="uploads").label
    assert all(suffix in label for suffix in LOG_SUFFIXES), label
    assert "ArduPilot DataFlash .BIN / .bin" in label and "MAVLink telemetry .tlog" in label
