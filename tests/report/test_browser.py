"""The report in a real browser with the network off: every figure drawn, nothing fetched.

Headless Chromium (uuvlab.devtools.browser) opens the file:// page with the
network emulated offline; the page's loader inflates Plotly and draws every
figure, then sets ``<body data-ready="drawn">``: the wait is on that condition.
"""

from __future__ import annotations

import pytest

from tests.browser import needs_browser
from uuvlab.devtools import browser as web

from .conftest import Made

pytestmark = needs_browser

# Per plot: its SVG line paths and bars with geometry (what a reader sees drawn).
_DRAWN_JS = """
return Array.from(document.querySelectorAll('.js-plotly-plot')).map(p => {
  const lines = Array.from(p.querySelectorAll('.scatterlayer path.js-line'))
    .filter(e => (e.getAttribute('d') || '').length > 10).length;
  const bars = Array.from(p.querySelectorAll('.barlayer .point path'))
    .filter(e => (e.getAttribute('d') || '').length > 4).length;
  return {id: p.id, lines: lines, bars: bars};
});
"""
_FETCHED_JS = "return performance.getEntriesByType('resource').map(e => e.name);"


@pytest.fixture
def offline_browser(tmp_path):
    """A headless Chromium whose network is emulated offline before any page is opened."""
    with web.chromium(tmp_path / "profile", window_size=(1300, 1600)) as drv:
        drv.set_network_conditions(offline=True, latency=0, download_throughput=0, upload_throughput=0)
        yield drv


@pytest.mark.parametrize("which", ["plain", "anonymous"])
def test_report_draws_every_figure_offline(offline_browser, request, which) -> None:
    from selenium.webdriver.support.ui import WebDriverWait

    made: Made = request.getfixturevalue(which)
    drv = offline_browser
    drv.get(made.html_path.as_uri())
    WebDriverWait(drv, 120).until(lambda d: d.execute_script("return document.body.dataset.ready") != "no")
    status = drv.execute_script("return document.getElementById('report-status').textContent")
    assert drv.execute_script("return document.body.dataset.ready") == "drawn", status
    plots = drv.execute_script(_DRAWN_JS)
    expected = made.text.count('class="uuvlab-figure"')
    assert len(plots) == expected >= 5  # the Mission page's 5 figures (+ the compare overlay in the plain one)
    for p in plots:
        assert p["lines"] + p["bars"] > 0, p
    # the deviation figure holds its histogram: bars drawn there
    assert any(p["bars"] > 5 for p in plots)
    assert not [u for u in drv.execute_script(_FETCHED_JS) if u.startswith(("http:", "https:"))]
    assert "Table 6" in drv.find_element("css selector", "#table6").text


@pytest.mark.timeout(600)
@pytest.mark.parametrize(
    "reproducer",
    ["report-name-breaks-page/<!--<script>.bag", "report-config-breaks-page/software-version-comment.bag"],
)
def test_h2_a_name_or_recorded_text_with_comment_and_script_still_draws(offline_browser, tmp_path, reproducer) -> None:
    """Issue 26 H2: ``<!--<script>`` in the log's name or its recorded software_version; every figure drawn."""
    import shutil

    from selenium.webdriver.support.ui import WebDriverWait

    from tests.logs.paths import HOSTILE
    from uuvlab.cli import main

    log = tmp_path / "in" / (HOSTILE / "turn3" / reproducer).name
    log.parent.mkdir()
    shutil.copy(HOSTILE / "turn3" / reproducer, log)
    out = tmp_path / "r.html"
    assert main(["report", str(log), "--html", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    drv = offline_browser
    drv.get(out.as_uri())
    WebDriverWait(drv, 120).until(lambda d: d.execute_script("return document.body.dataset.ready") != "no")
    assert drv.execute_script("return document.body.dataset.ready") == "drawn"
    plots = drv.execute_script(_DRAWN_JS)
    assert len(plots) == text.count('class="uuvlab-figure"') >= 5
    assert all(p["lines"] + p["bars"] > 0 for p in plots), plots
    manifest = drv.execute_script("return JSON.parse(document.getElementById('uuvlab-manifest').textContent)")
    assert "<!--" in str(manifest)  # the payload is in the data, whole, and did nothing
