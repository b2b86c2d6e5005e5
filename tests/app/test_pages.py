"""One AppTest per dashboard page, on real logs (datasets/ and uploads), never a page exception."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import pytest
from streamlit.testing.v1 import AppTest

from uuvlab.logs import sha256_of

from .conftest import APP, DATASETS, cli_table6

#: the Mission page's tabs below its main figure (app/views/mission.py MORE)
MORE = ("Deviation histogram", "Probe ranges", "Thrusts", "Path in the tunnel")
CASE1 = DATASETS / "paper" / "case-1.bag"
POOL01 = DATASETS / "pool-campaign" / "01-case1-left.bag"  # its campaign.toml sets a from:20 window


def _app() -> AppTest:
    at = AppTest.from_file(str(APP), default_timeout=120)
    at.run()
    assert not at.exception
    return at


def _select(at: AppTest, path: Path) -> None:
    at.sidebar.selectbox(key="log_sha").set_value(sha256_of(path)).run()
    assert not at.exception


def _texts(at: AppTest) -> str:
    parts = [
        e.value
        for kind in ("markdown", "caption", "success", "error", "info", "warning", "subheader", "title")
        for e in getattr(at, kind)
    ]
    return "\n".join(str(p) for p in parts)


def test_logs_upload_shows_topics_and_keeps_one_copy(workspace_env, tmp_path, monkeypatch):
    monkeypatch.setenv("UUVLAB_DATASETS", str(tmp_path / "no-datasets"))  # an empty library: the upload is new
    at = _app()
    data = CASE1.read_bytes()
    at.file_uploader(key="uploads").set_value(("case-1.bag", data, "application/octet-stream")).run()
    assert not at.exception and not at.error
    topics = at.table[0].value
    assert "/compass/heading" in topics.index and "/sonar/bow_left" in topics.index
    assert int(topics.loc["/compass/heading", "messages"]) == 1201  # 60 s at 20 Hz, + the reading at t = 0
    assert at.sidebar.selectbox(key="log_sha").value == sha256_of(CASE1)
    # the same bytes under another (hostile) name: still one copy, and no path from the name
    at.file_uploader(key="uploads").set_value(("../../etc/case-1 again.bag", data, "application/octet-stream")).run()
    assert not at.exception and not at.error
    stored = list((workspace_env / "logs").iterdir())
    assert [p.name for p in stored] == [sha256_of(CASE1)]
    assert [p.name for p in stored[0].iterdir()] == ["case-1.bag"]


def test_logs_several_uploads_at_once_each_shown(workspace_env, tmp_path, monkeypatch):
    monkeypatch.setenv("UUVLAB_DATASETS", str(tmp_path / "no-datasets"))
    at = _app()
    mcap = DATASETS / "paper" / "case-2.mcap"
    at.file_uploader(key="uploads").set_value(
        [("case-1.bag", CASE1.read_bytes(), "x"), ("case-2.mcap", mcap.read_bytes(), "x")]
    ).run()
    assert not at.exception and not at.error
    assert sorted(p.name for p in (workspace_env / "logs").iterdir()) == sorted([sha256_of(CASE1), sha256_of(mcap)])
    assert len(at.table) == 2  # the selected log's topics, and the other upload's in its expander
    assert sorted(m.value for m in at.metric if m.label == "format") == ["mcap", "ros1"]


def test_logs_malformed_upload_is_an_error_message(workspace_env, tmp_path, monkeypatch):
    monkeypatch.setenv("UUVLAB_DATASETS", str(tmp_path / "no-datasets"))
    at = _app()
    at.file_uploader(key="uploads").set_value(
        ("broken.bag", b"#ROSBAG V2.0\nthis is no bag", "application/octet-stream")
    ).run()
    assert not at.exception
    assert at.error and "broken.bag" in at.error[0].value
    evil = io.BytesIO()
    with zipfile.ZipFile(evil, "w") as zf:
        zf.writestr("../outside.bag", CASE1.read_bytes()[:1000])
    at.file_uploader(key="uploads").set_value(("evil.zip", evil.getvalue(), "application/zip")).run()
    assert not at.exception
    assert any("outside the archive" in e.value for e in at.error)
    assert not (tmp_path / "outside.bag").exists() and not (workspace_env / "outside.bag").exists()
    assert list((workspace_env / "logs").iterdir()) == []  # nothing refused stays in the library


def test_logs_refuses_a_file_over_the_upload_limit(workspace_env, tmp_path, monkeypatch):
    from streamlit import config

    monkeypatch.setenv("UUVLAB_DATASETS", str(tmp_path / "no-datasets"))
    before = config.get_option("server.maxUploadSize")
    config.set_option("server.maxUploadSize", 1)  # MB
    try:
        at = _app()
        at.file_uploader(key="uploads").set_value(("big.bag", b"#ROSBAG V2.0\n" + bytes(1_200_000), "x")).run()
    finally:
        config.set_option("server.maxUploadSize", before)
    assert not at.exception
    assert at.error and "big.bag: refused, larger than the upload limit of 1 MB" in at.error[0].value
    assert list((workspace_env / "logs").iterdir()) == []


def test_server_settings_bind_loopback_with_xsrf_and_1gb_uploads():
    import tomllib

    cfg = tomllib.loads((APP.parents[1] / ".streamlit" / "config.toml").read_text())["server"]
    assert cfg["address"] == "127.0.0.1" and cfg["enableXsrfProtection"] is True and cfg["maxUploadSize"] == 1024


def test_logs_zip_of_a_ros2_bag_folder(workspace_env, tmp_path, monkeypatch):
    monkeypatch.setenv("UUVLAB_DATASETS", str(tmp_path / "no-datasets"))
    bag = DATASETS / "pool-campaign" / "07-dropout-burst"
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for f in sorted(bag.iterdir()):
            zf.write(f, f"07-dropout-burst/{f.name}")
    at = _app()
    at.file_uploader(key="uploads").set_value(("dropout.zip", buf.getvalue(), "application/zip")).run()
    assert not at.exception and not at.error
    assert "/compass/heading" in at.table[0].value.index
    assert "ros2" in at.metric[0].value


def test_mission_table6_equals_uuvlab_score(workspace_env, tmp_path):
    at = _app()
    for path in (CASE1, POOL01):
        _select(at, path)
        at.switch_page("views/mission.py").run()
        assert not at.exception and not at.error
        got = {m.label: m.value for m in at.metric}
        want = cli_table6(path, tmp_path)
        assert (got["max |e| (deg)"], got["mean e (deg)"], got["std e (deg)"], got["result"]) == (
            want["max"],
            want["mean"],
            want["std"],
            want["result"],
        )
        # one figure on one time axis, and the first tab's (the others are drawn when opened)
        assert [c.key for c in at.get("plotly_chart")] == ["fig_timeline", "fig_histogram"]
    assert "from t = 20 s" in _texts(at)  # the pool campaign's window, as `uuvlab score` applies it


def _tab_charts(at: AppTest, sha: str) -> dict[str, dict]:
    """Every figure of the Mission page, each tab opened in turn: key -> the figure's JSON."""
    import json

    charts = {}
    for tab in MORE:
        at.session_state[f"mission_tabs_{sha}"] = tab
        at.run()
        assert not at.exception
        charts.update({c.key: json.loads(c.proto.spec) for c in at.get("plotly_chart")})
    return charts


def test_mission_time_range_moves_every_plot(workspace_env):
    at = _app()
    _select(at, CASE1)
    at.switch_page("views/mission.py").run()
    at.slider[0].set_value((10.0, 20.0)).run()
    assert not at.exception
    charts = _tab_charts(at, sha256_of(CASE1))
    assert set(charts) == {"fig_timeline", "fig_histogram", "fig_ranges", "fig_thrusts", "fig_tunnel"}
    timed = set()
    for key, fig in charts.items():
        layout = fig["layout"]
        axes = [k for k in layout if k.startswith("xaxis")]
        if not any(layout[a].get("title", {}).get("text") == "time (s)" for a in axes):
            continue  # the histogram (deviation) and the path (along the tunnel)
        timed.add(key)
        assert all(layout[a]["range"] == [10.0, 20.0] for a in axes), key
        # the drawn samples are those of the window (downsampled lines keep their ends inside it)
        for tr in fig["data"]:
            if tr.get("type") == "scatter" and tr.get("mode") == "lines":
                xs = _array(tr["x"])
                assert xs.size and 10.0 - 1e-3 <= xs.min() and xs.max() <= 20.0 + 1e-3, (key, tr.get("name"))
    assert timed == {"fig_timeline", "fig_ranges", "fig_thrusts"}


def test_replay_identical_then_diverged_after_whatif(workspace_env):
    at = _app()
    _select(at, CASE1)
    at.switch_page("views/replay.py").run()
    assert not at.exception
    assert at.success and at.success[0].value.startswith("**IDENTICAL**")
    assert not at.error
    sha = sha256_of(CASE1)
    at.number_input(key=f"wi_planner.planning_distance_m_{sha}").set_value(5.0)
    at.button[0].click().run()  # the form's submit button
    assert not at.exception
    assert at.error and at.error[0].value.startswith("**DIVERGED**")
    assert "planner.planning_distance_m = 5.0" in at.error[0].value
    text = _texts(at)
    assert "First divergence at" in text and "open-loop" in text
    # the config table marks exactly the changed key
    changed = [df for df in (d.value for d in at.dataframe) if "changed" in getattr(df, "columns", [])]
    assert changed and list(changed[0].loc[changed[0]["changed"], "key"]) == ["planner.planning_distance_m"]


def _array(value):
    """A plotly JSON array: a list, or a typed array {"dtype", "bdata"} (base64)."""
    import base64

    import numpy as np

    if isinstance(value, dict):
        return np.frombuffer(base64.b64decode(value["bdata"]), dtype=np.dtype(value["dtype"]))
    return np.asarray(value, dtype=float)


def _dataset_runs() -> set:
    """Every log of datasets/, listed by hand: .bag/.mcap files, and ROS 2 bag folders."""
    out = set()
    for folder in DATASETS.iterdir():
        if not folder.is_dir():
            continue
        for p in folder.iterdir():
            if p.is_file() and p.suffix in (".bag", ".mcap"):
                out.add(str(p.relative_to(DATASETS.parent)))
            elif p.is_dir() and (p / "metadata.yaml").is_file():
                out.add(str(p.relative_to(DATASETS.parent)))
    return out


@pytest.mark.slow
def test_campaign_scores_datasets_and_lists_every_run(workspace_env):
    at = _app()
    at.switch_page("views/campaign.py").run()
    assert not at.exception
    at.button(key="camp_go").click().run()
    assert not at.exception and not at.error
    board = next(d.value for d in at.dataframe if "result" in getattr(d.value, "columns", []))
    board = getattr(board, "data", board)  # a Styler carries its frame
    assert set(board["file"]) == _dataset_runs()
    assert len(board) == len(_dataset_runs()) and "ERROR" not in set(board["result"])
    # expected verdicts of the datasets' campaign.toml hold
    assert set(board.loc[board["expected"] == "fail", "result"]) == {"FAIL"}
    assert {"Download CSV", "Download HTML"} <= {b.proto.label for b in at.get("download_button")}
    # the paper folder again under another name: the comparison matches its 3 runs, all the same
    at.multiselect(key="camp_folders").set_value([str(DATASETS / "paper")])
    at.text_input(key="camp_name").set_value("paper-again")
    at.button(key="camp_go").click().run()
    assert not at.exception and not at.error
    at.selectbox(key="cmp_a").set_value("paper")
    at.selectbox(key="cmp_b").set_value("paper-again").run()
    assert "matched 3 runs: **0 better, 0 worse, 3 same**" in _texts(at)
    # the database mode lists the same runs without scoring anything
    at.radio(key="camp_mode").set_value("A campaign already in the database").run()
    at.multiselect(key="camp_pick").set_value(["paper"]).run()
    assert not at.exception
    paper = next(d.value for d in at.dataframe if "result" in getattr(d.value, "columns", []))
    paper = getattr(paper, "data", paper)
    assert set(paper["file"]) == {r for r in _dataset_runs() if r.startswith("datasets/paper/")}
    at.radio(key="camp_mode").set_value("Score folders").run()
    # through to the Mission page of one run
    at.selectbox(key="camp_open_pick").set_value(str(CASE1))
    at.button(key="camp_open").click().run()
    assert not at.exception
    assert at.sidebar.selectbox(key="log_sha").value == sha256_of(CASE1)
    assert any(m.label == "std e (deg)" for m in at.metric)


def test_a_log_without_uuv_signals_gives_messages_on_every_page(workspace_env, tmp_path, monkeypatch):
    """ros_comm's own test bag (tests/data/public, see its PROVENANCE.tsv): no compass, no sonar."""
    monkeypatch.setenv("UUVLAB_DATASETS", str(tmp_path / "no-datasets"))
    bag = Path(__file__).resolve().parents[1] / "data" / "public" / "test.bag"
    at = _app()
    at.file_uploader(key="uploads").set_value(("test.bag", bag.read_bytes(), "x")).run()
    assert not at.exception
    shown = _texts(at)
    assert "signal-missing" in str([d.value for d in at.dataframe]) or "Missing" in shown
    for page, word in (("views/mission.py", "cannot be scored"), ("views/replay.py", "cannot be replayed")):
        at.switch_page(page).run()
        assert not at.exception
        assert at.error and word in at.error[0].value


def test_logs_signal_map_edited_saved_and_used(workspace_env):
    at = _app()
    _select(at, CASE1)
    sha = sha256_of(CASE1)
    area = at.text_area(key=f"map_{sha}")
    text = area.value
    assert '[ground_truth]\ntopic = "/sim/ground_truth"' in text
    area.set_value(text.replace('[ground_truth]\ntopic = "/sim/ground_truth"\n', ""))
    at.button(key=f"save_{sha}").click().run()
    assert not at.exception and not at.error
    saved = workspace_env / "maps" / f"{sha}.toml"
    assert saved.is_file() and "/sim/ground_truth" not in saved.read_text()
    at.switch_page("views/mission.py").run()
    assert not at.exception
    # no ground truth read: no path in the tunnel (no tab for it), and one line says why
    assert "fig_tunnel" not in _tab_charts(at, sha)
    assert any("path in the tunnel (no ground truth: not a simulated run)" in c.value for c in at.caption)
    # a broken map is refused with a message and the saved one stays
    at.switch_page("views/logs.py").run()
    at.text_area(key=f"map_{sha}").set_value("[heading]\ntopic = ''\n")  # a bare name is fine now; an empty one is not
    at.button(key=f"save_{sha}").click().run()
    assert not at.exception
    assert at.error and "Topic map not saved" in at.error[0].value
    assert saved.is_file() and "/sim/ground_truth" not in saved.read_text()  # the good map stays
