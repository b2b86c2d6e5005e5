"""The download button of the Mission and Replay pages: there, and its file is the report.

The button's data is deferred (built when clicked, on Streamlit's own thread):
the test keeps the callable Streamlit's media file manager registers for it
(the real one, wrapped to record it) and calls it as a click would.
"""

from __future__ import annotations

import re

import pytest
from streamlit.runtime.media_file_manager import MediaFileManager
from streamlit.testing.v1 import AppTest

from uuvlab.logs import sha256_of
from uuvlab.report.build import build_report

from .conftest import CASE1, REPO

APP = REPO / "app" / "streamlit_app.py"
LABEL = "Download report (HTML)"


@pytest.fixture
def app_env(tmp_path, monkeypatch):
    monkeypatch.setenv("UUVLAB_WORKSPACE", str(tmp_path / "ws"))
    monkeypatch.setenv("UUVLAB_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("UUVLAB_DATASETS", raising=False)
    registered: dict[str, object] = {}
    real = MediaFileManager.add_deferred

    def recording(self, data_callable, mimetype, coordinates, file_name=None, **kw):
        registered[file_name] = (data_callable, mimetype)
        return real(self, data_callable, mimetype, coordinates, file_name, **kw)

    monkeypatch.setattr(MediaFileManager, "add_deferred", recording)
    return registered


def _page(path: str) -> AppTest:
    at = AppTest.from_file(str(APP), default_timeout=120)
    at.run()
    at.sidebar.selectbox(key="log_sha").set_value(sha256_of(CASE1)).run()
    at.switch_page(path).run()
    assert not at.exception
    return at


def _manifest_sha(html: str) -> str:
    m = re.search(r'"sha256": "([0-9a-f]{64})"', html)
    assert m is not None
    return m.group(1)


@pytest.mark.parametrize("page", ["views/mission.py", "views/replay.py"])
def test_page_offers_the_report_of_its_log(app_env, page) -> None:
    at = _page(page)
    buttons = [b for b in at.get("download_button") if b.proto.label == LABEL]
    assert len(buttons) == 1 and buttons[0].proto.deferred_file_id
    made, mime = app_env["case-1-report.html"]
    assert mime == "text/html"
    html = made().decode()
    expected = build_report(CASE1, command=re.search(r"Made again with: <code>([^<]*)</code>", html).group(1)).html
    # the same page as `uuvlab report` of the same file, but named as the library names it
    assert html == expected
    assert _manifest_sha(html) == sha256_of(CASE1)


def test_anonymised_toggle_gives_the_anonymised_report(app_env) -> None:
    at = _page("views/mission.py")
    at.toggle(key="mission_report_anonymise").set_value(True).run()
    assert not at.exception
    html = app_env["case-1-report.html"][0]().decode()
    assert str(CASE1.parent) not in html.split("uuvlab-plotly-bundle", 1)[0]
    assert "uuvlab report run --html run-report.html --anonymise" in html  # the run's alias, not its name


def test_heading_only_log_reported_with_the_target_entered_on_the_page(app_env, tmp_path, monkeypatch) -> None:
    from tests.logs.gazebo import write_imu_only

    ds = tmp_path / "datasets"
    ds.mkdir()
    bag = write_imu_only(ds / "imu-only", 59.0, 4.0)
    monkeypatch.setenv("UUVLAB_DATASETS", str(ds))
    at = AppTest.from_file(str(APP), default_timeout=120)
    at.run()
    sha = sha256_of(bag)
    at.sidebar.selectbox(key="log_sha").set_value(sha).run()
    at.switch_page("views/mission.py").run()
    at.number_input(key=f"target_{sha}").set_value(60.0).run()
    assert not at.exception
    html = app_env["imu-only-report.html"][0]().decode()
    assert '"target": "given: fixed 60 deg"' in html and "--target-deg 60" in html
    card = html.split("id='table6'", 1)[1].split("</section>", 1)[0]
    assert re.findall(r"<td class=num>([^<]*)</td>", card)[:3] == ["1.000", "-1.000", "0.000"]  # 59 vs 60 deg


# A page of its own that calls the helper with runs to compare (as the Compare page would).
_COMPARE_SCRIPT = """
import sys
sys.path.insert(0, {app!r})
import appkit
from views.report_button import report_download

entries = {{e.name: e for e in appkit.workspace().entries()}}
report_download(entries["case-1.bag"], key="cmp_report", compare=[entries["case-2.mcap"]])
"""


def test_report_with_runs_to_compare(app_env) -> None:
    at = AppTest.from_string(_COMPARE_SCRIPT.format(app=str(REPO / "app")), default_timeout=120)
    at.run()
    assert not at.exception
    assert [b.proto.label for b in at.get("download_button")] == [LABEL]
    html = app_env["case-1-report.html"][0]().decode()
    part = html.split("id='compare'", 1)[1].split("</section>", 1)[0]
    assert "<td>case-1.bag</td>" in part and "<td>case-2.mcap</td>" in part
    assert "--compare " in html and "case-2.mcap --html case-1-report.html" in html


@pytest.mark.slow
def test_campaign_page_offers_the_report_of_the_run_picked(app_env, tmp_path) -> None:
    from uuvlab.cli import main

    folder = tmp_path / "camp"
    folder.mkdir()
    (folder / CASE1.name).write_bytes(CASE1.read_bytes())
    # scored on the command line into the default store (the workspace's), as a user would
    assert main(["score", str(folder), "--campaign", "pool-day"]) == 0
    at = AppTest.from_file(str(APP), default_timeout=120)
    at.run()
    at.switch_page("views/campaign.py").run()
    assert not at.exception
    buttons = [b for b in at.get("download_button") if b.proto.label == LABEL]
    assert len(buttons) == 1 and buttons[0].proto.deferred_file_id
    html = app_env["case-1-report.html"][0]().decode()
    assert _manifest_sha(html) == sha256_of(CASE1)
