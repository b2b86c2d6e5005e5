"""Issue 26's report reproducers: H2 (JSON in the page escapes < > &) and H3 (anonymised names).

The browser half of H2 (every figure drawn with the payload in the page) is in test_browser.py.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

from tests.logs.paths import HOSTILE

TURN3 = HOSTILE / "turn3"
QGC = TURN3 / "anonymise-date-in-name" / "2023-04-18 11-03-34.tlog"


@pytest.mark.parametrize("payload", ["<!--<script>", "</script><script>alert(1)</script>", "&lt;&amp;", "-->]]>"])
def test_h2_script_json_has_no_character_an_html_parser_acts_on(payload: str) -> None:
    from uuvlab.report.page import script_json

    text = script_json({"name": payload, "nested": [payload]})
    assert not set("<>&") & set(text)
    assert json.loads(text) == {"name": payload, "nested": [payload]}


@pytest.mark.timeout(600)
def test_h2_the_name_payload_stays_inside_its_script_elements(tmp_path: Path) -> None:
    from uuvlab.cli import main

    log = tmp_path / "<!--<script>.bag"
    shutil.copy(TURN3 / "report-name-breaks-page" / "<!--<script>.bag", log)
    out = tmp_path / "r.html"
    assert main(["report", str(log), "--html", str(out)]) == 0
    html = out.read_text(encoding="utf-8")
    for body in re.findall(r'<script type="application/json"[^>]*>(.*?)</script>', html, flags=re.S):
        assert not set("<>&") & set(body)


@pytest.mark.timeout(600)
def test_h3_anonymised_report_of_a_qgc_named_tlog_holds_no_date_time_or_name(tmp_path: Path, capsys) -> None:
    from uuvlab.cli import main

    log = tmp_path / QGC.name
    shutil.copy(QGC, log)
    out = tmp_path / "a.html"
    assert main(["report", str(log), "--anonymise", "--html", str(out)]) == 0
    page = out.read_text(encoding="utf-8").split('id="uuvlab-plotly-bundle"')[0]
    for private in ("2023-04-18", "11-03-34", "11:03:34", QGC.name, str(tmp_path)):
        assert private not in page, private
    manifest = json.loads(re.search(r'id="uuvlab-manifest">(.*?)</script>', page, flags=re.S).group(1))
    assert manifest["runs"][0]["name"] == "run"


def test_h3_the_check_refuses_the_host_name_and_a_date_in_the_name(tmp_path: Path, monkeypatch) -> None:
    from uuvlab.report import anonymous
    from uuvlab.report.content import gather
    from uuvlab.report.errors import ReportError

    log = tmp_path / QGC.name
    shutil.copy(QGC, log)
    run = gather(log, name="run")
    monkeypatch.setattr(anonymous.socket, "gethostname", lambda: "pool-laptop.lab")
    anonymous.check_anonymous("<p>run</p>", [run], log)
    for leak in ("recorded on pool-laptop", "on 2023-04-18", "at 11-03-34"):
        with pytest.raises(ReportError, match="would still hold"):
            anonymous.check_anonymous(f"<p>{leak}</p>", [run], log)
