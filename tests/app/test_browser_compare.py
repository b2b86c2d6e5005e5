"""The Compare runs page in a real browser: three dataset runs picked through the page's own multiselect,
every chart drawn with every trace, the event legend entries shown, a screenshot in tests/artifacts/ (and,
with UUVLAB_UPDATE_SCREENSHOTS=1, the README's copy at docs/dashboard-compare.png).

`streamlit run` on 127.0.0.1 with Debian's chromium + chromedriver (uuvlab.devtools.browser); every wait is
on a condition of the page, never a fixed pause.
"""

from __future__ import annotations

import os
import shutil

import pytest

from tests.browser import needs_browser
from uuvlab.devtools import browser as web

from .conftest import DATASETS, REPO

ARTIFACTS = REPO / "tests" / "artifacts"
SCREENSHOT = ARTIFACTS / "compare.png"
DOCS_COPY = REPO / "docs" / "dashboard-compare.png"
PICK = ("case-1.bag", "13-bend", "08-dead-probe")

pytestmark = needs_browser

# Every Plotly chart on the page has drawn each of its visible traces (one SVG trace group each) and its
# legend: returns [traces drawn, traces expected, legend entries] per chart, or null while one is not drawn.
CHARTS_JS = """
const plots = Array.from(document.querySelectorAll('[data-testid="stPlotlyChart"] .js-plotly-plot'));
const out = [];
for (const p of plots) {
  if (!p._fullData || !p._fullLayout) return null;
  const shown = p._fullData.filter(t => t.visible === true).length;
  const drawn = p.querySelectorAll('g.trace.scatter').length;
  if (drawn < shown) return null;
  out.push([drawn, shown, Array.from(p.querySelectorAll('.legend .legendtext')).map(e => e.textContent)]);
}
return out;
"""


@pytest.fixture
def server(tmp_path):
    with web.dashboard(tmp_path, DATASETS) as url:
        yield url


@pytest.fixture
def browser(tmp_path):
    with web.chromium(tmp_path / "chromium-profile", window_size=(1500, 2300)) as drv:
        yield drv


def _pick(drv, text: str) -> None:
    """Type ``text`` into the Runs multiselect and take the option it leaves (as a person would).

    The sidebar's log is already picked (the page starts from it): nothing to do for it.
    """
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    tags = drv.find_element(By.CSS_SELECTOR, '.st-key-cmp_runs [data-testid="stMultiSelectTagsContainer"]')
    if text in tags.text:
        return
    box = drv.find_element(By.CSS_SELECTOR, ".st-key-cmp_runs input")
    box.click()
    box.send_keys(text)
    web.wait_for(drv, '[role="option"]', text=text)
    box.send_keys(Keys.ENTER, Keys.ESCAPE)
    web.wait_for(drv, ".st-key-cmp_runs", text=text)


def test_compare_three_runs_every_chart_drawn_and_screenshot(server, browser):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    drv = browser
    drv.get(server)
    web.wait_for(drv, '[data-testid="stSidebarNav"]', limit_s=90)
    web.settle(drv, limit_s=90)
    web.open_page(drv, "Compare runs", limit_s=90)
    for text in PICK:
        _pick(drv, text)
    web.wait_for(drv, '[data-testid="stMain"]', text="Log issues", limit_s=180)
    web.settle(drv, limit_s=180)
    charts = WebDriverWait(drv, 120).until(lambda d: d.execute_script(CHARTS_JS))
    assert len(charts) == 1
    drawn, shown, legend = charts[0]
    assert shown == 12 and drawn >= shown  # three runs x four panels
    for text in PICK:
        assert any(text in entry for entry in legend), legend
    assert "target change" in legend and "planner ONE_SIDE / NO_WALLS" in legend
    main = web.main_text(drv)
    assert "Table 6 of each run" in main and "Settings that differ" in main and "Log issues" in main
    # Table 6, the settings that differ, the log issues (tables draw on a canvas: counted, their text is in AppTest)
    assert len(drv.find_elements(By.CSS_SELECTOR, '[data-testid="stDataFrame"]')) >= 3
    drv.save_screenshot(str(SCREENSHOT))
    if os.environ.get("UUVLAB_UPDATE_SCREENSHOTS"):  # the README's copy, only when asked: a test run leaves docs/ alone
        shutil.copyfile(SCREENSHOT, DOCS_COPY)
