"""The dashboard in a real browser: ``streamlit run`` on 127.0.0.1, driven by headless Chromium.

One set of helpers for everything that needs the page as a person sees it:
``tests/app/test_browser.py``, ``scripts/dashboard_screenshots.py`` and a
browser benchmark. Needs Debian's ``chromium`` and ``chromium-driver``
(``scripts/system-packages.txt``) and the ``selenium`` package.

Every wait here is a wait on a condition of the page (an element, a text,
Streamlit's script state), bounded by a timeout: never a fixed pause, so a
slow machine waits longer and a fast one does not wait at all. Selenium is
imported inside the functions, so importing this module costs nothing.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import IO, TYPE_CHECKING

if TYPE_CHECKING:
    from selenium.webdriver.remote.webdriver import WebDriver
    from selenium.webdriver.remote.webelement import WebElement

#: Debian's chromium and its driver (None when not installed).
CHROMIUM = shutil.which("chromium")
CHROMEDRIVER = shutil.which("chromedriver")

#: Flags for a quiet, reproducible headless Chromium (no GPU, no network chatter, no first-run UI).
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
)

# The whole page (app root) carries Streamlit's script state; "notRunning" is a finished run.
_FINISHED_JS = (
    "const app = document.querySelector('[data-testid=\"stApp\"]');"
    "return app !== null && app.getAttribute('data-test-script-state') === 'notRunning'"
    " && document.querySelector('[data-stale=\"true\"]') === null;"
)
# The main area shows the heading arguments[0] (st.title of the page).
_TITLED_JS = (
    "return Array.from(document.querySelectorAll('[data-testid=\"stMain\"] h1'))"
    ".some(h => h.innerText.trim() === arguments[0]);"
)
# A Plotly chart is drawn once its container holds Plotly's SVG.
_PLOTS_DRAWN_JS = (
    "return Array.from(document.querySelectorAll('[data-testid=\"stPlotlyChart\"]'))"
    ".every(c => c.querySelector('.main-svg') !== null);"
)
#: Every Plotly div has drawn all its traces: SVG traces as trace groups, WebGL (``*gl``) ones on a sized canvas.
TRACES_DRAWN_JS = """
const charts = Array.from(document.querySelectorAll('[data-testid="stPlotlyChart"]'));
const plots = Array.from(document.querySelectorAll('.js-plotly-plot'));
if (plots.length < charts.length) return false;
return plots.every(p => {
  if (!p._fullData || !p._fullLayout) return false;
  const shown = p._fullData.filter(t => t.visible === true);
  const svg = shown.filter(t => !String(t.type).endsWith('gl')).length;
  if (p.querySelectorAll('g.trace').length < svg) return false;
  if (shown.length === svg) return true;
  const c = p.querySelector('canvas');
  return c !== null && c.width > 0;
});
"""


def have_browser() -> bool:
    """True when both chromium and chromedriver are on the PATH."""
    return bool(CHROMIUM and CHROMEDRIVER)


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def wait_healthy(url: str, proc: subprocess.Popen[bytes], limit_s: float = 60.0) -> None:
    """Wait until the Streamlit server at ``url`` answers its health check.

    Raises ``AssertionError`` when the server exits first or ``limit_s`` passes.
    """
    end = time.monotonic() + limit_s
    while time.monotonic() < end:
        try:
            with urllib.request.urlopen(url + "/_stcore/health", timeout=2) as r:
                if r.status == 200:
                    return
        except OSError:
            pass
        try:
            # the pause between two checks is itself a wait on a condition: the server exiting
            proc.wait(timeout=0.3)
        except subprocess.TimeoutExpired:
            continue
        raise AssertionError(f"streamlit exited with {proc.returncode}")
    raise AssertionError(f"streamlit did not become healthy within {limit_s:g} s")


@contextmanager
def streamlit_server(
    app: Path,
    env: Mapping[str, str] | None = None,
    *,
    cwd: Path | None = None,
    log: IO[bytes] | None = None,
    limit_s: float = 60.0,
) -> Iterator[str]:
    """``streamlit run app`` on a free 127.0.0.1 port; yields its URL once healthy, stops it after.

    ``env`` replaces the server's environment (default: this process's);
    ``log`` receives its stdout and stderr (default: discarded).
    """
    port = free_port()
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "streamlit",
            "run",
            str(app),
            "--server.address",
            "127.0.0.1",
            "--server.port",
            str(port),
            "--server.headless",
            "true",
            "--browser.gatherUsageStats",
            "false",
        ],
        cwd=cwd,
        env=dict(env) if env is not None else None,
        stdout=log if log is not None else subprocess.DEVNULL,
        stderr=subprocess.STDOUT,
        start_new_session=True,  # its own process group: stopping it stops everything it started
    )
    try:
        url = f"http://127.0.0.1:{port}"
        wait_healthy(url, proc, limit_s)
        yield url
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=15)


#: the checkout this module lies in (the dashboard's entry script is ``app/streamlit_app.py`` there)
REPO = Path(__file__).resolve().parents[2]


@contextmanager
def dashboard(tmp_path: Path, datasets: Path, *, limit_s: float = 60.0) -> Iterator[str]:
    """The checkout's dashboard on a free port, its library ``datasets`` and its workspace and
    cache in ``tmp_path`` (``ws``, ``cache``); the server's output goes to ``tmp_path/streamlit.log``."""
    env = dict(
        os.environ,
        UUVLAB_WORKSPACE=str(tmp_path / "ws"),
        UUVLAB_DATASETS=str(datasets),
        UUVLAB_CACHE_DIR=str(tmp_path / "cache"),
    )
    app = REPO / "app" / "streamlit_app.py"
    with (
        (tmp_path / "streamlit.log").open("wb") as log,
        streamlit_server(app, env, cwd=REPO, log=log, limit_s=limit_s) as url,
    ):
        yield url


@contextmanager
def chromium(profile_dir: Path, window_size: tuple[int, int] = (1500, 2200)) -> Iterator[WebDriver]:
    """A headless Chromium (``CHROMIUM_FLAGS``) with its profile in ``profile_dir``; quit after."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    if not have_browser():
        raise RuntimeError("Debian chromium / chromium-driver not installed (scripts/system-packages.txt)")
    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)
    for flag in (*CHROMIUM_FLAGS, f"--user-data-dir={profile_dir}", f"--window-size={window_size[0]},{window_size[1]}"):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})  # the console, for console_lines()
    drv = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=opts)
    drv.set_page_load_timeout(60)
    try:
        yield drv
    finally:
        drv.quit()


def wait_for(drv: WebDriver, css: str, limit_s: float = 60.0, text: str | None = None) -> WebElement:
    """The first element matching ``css``, once present (and holding ``text``, when given)."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support import expected_conditions as ec
    from selenium.webdriver.support.ui import WebDriverWait

    wait = WebDriverWait(drv, limit_s)
    if text is not None:
        wait.until(ec.text_to_be_present_in_element((By.CSS_SELECTOR, css), text))
    return wait.until(ec.presence_of_element_located((By.CSS_SELECTOR, css)))


def settle(drv: WebDriver, limit_s: float = 60.0) -> None:
    """Wait until the app's script run is over and every Plotly chart is drawn.

    Call it after a condition that only the new run can meet (a text it
    writes, the page's title): before the rerun starts, the page still shows
    the previous, finished run. Raises ``AssertionError`` when the page shows
    a Python exception.
    """
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    wait = WebDriverWait(drv, limit_s)
    wait.until(lambda d: bool(d.execute_script(_FINISHED_JS)))
    wait.until(lambda d: bool(d.execute_script(_PLOTS_DRAWN_JS)))
    shown = drv.find_elements(By.CSS_SELECTOR, '[data-testid="stException"]')
    assert not shown, shown[0].text


def wait_drawn(drv: WebDriver, title: str, limit_s: float = 180.0, poll_s: float = 0.02, *, charts: int = 0) -> None:
    """Until the page ``title`` is shown, its script run is over, at least ``charts`` Plotly charts are
    on it and every chart has drawn all its traces.

    The finer wait of a benchmark: ``settle`` only waits for each chart's first SVG. ``charts``
    matters: a page's plots may arrive after its run reports done (a fragment, a tab).
    """
    from selenium.webdriver.support.ui import WebDriverWait

    count = "return document.querySelectorAll('.js-plotly-plot').length;"
    wait = WebDriverWait(drv, limit_s, poll_frequency=poll_s)
    wait.until(lambda d: bool(d.execute_script(_TITLED_JS, title)))
    wait.until(lambda d: bool(d.execute_script(_FINISHED_JS)) and int(d.execute_script(count)) >= charts)
    wait.until(lambda d: bool(d.execute_script(TRACES_DRAWN_JS)))


def console_lines(drv: WebDriver) -> list[str]:
    """The browser console's messages since the last call (Chromium hands each line out once)."""
    from selenium.webdriver.chromium.webdriver import ChromiumDriver

    assert isinstance(drv, ChromiumDriver), "the console log is Chromium's (goog:loggingPrefs)"
    entries = drv.get_log("browser")  # type: ignore[no-untyped-call]  # selenium's get_log is not annotated
    return [str(e.get("message", "")) for e in entries]


def main_text(drv: WebDriver) -> str:
    """The text of the page's main area (the sidebar left out)."""
    from selenium.webdriver.common.by import By

    return str(drv.find_element(By.CSS_SELECTOR, '[data-testid="stMain"]').text)


def nav_link(drv: WebDriver, title: str) -> WebElement:
    """The sidebar's link to the page ``title``."""
    from selenium.webdriver.common.by import By

    links = drv.find_elements(By.CSS_SELECTOR, '[data-testid="stSidebarNav"] a')
    return next(a for a in links if a.text.strip().splitlines()[-1].strip() == title)


def open_page(drv: WebDriver, title: str, limit_s: float = 60.0) -> None:
    """Click the sidebar link of the page ``title`` and wait until that page has rendered.

    Each page starts with ``st.title(title)``: its heading is the sign the new run began.
    """
    from selenium.webdriver.support.ui import WebDriverWait

    nav_link(drv, title).click()
    # read in the page, in one step: a heading held across two WebDriver calls may be replaced between them
    WebDriverWait(drv, limit_s).until(lambda d: bool(d.execute_script(_TITLED_JS, title)))
    settle(drv, limit_s)


def click_button(drv: WebDriver, label: str, *, exact: bool = True) -> None:
    """Click the first button whose text is ``label`` (or contains it, with ``exact=False``)."""
    from selenium.webdriver.common.by import By

    for b in drv.find_elements(By.CSS_SELECTOR, "button"):
        text = b.text.strip()
        if text == label or (not exact and label in text):
            b.click()
            return
    raise AssertionError(f"no button {label!r} on the page")


def set_number(drv: WebDriver, aria_label: str, value: str, limit_s: float = 120.0) -> None:
    """Type ``value`` into the number input labelled ``aria_label`` (as a person would: select all, type, Tab),
    once it is drawn: on a busy machine a page's later widgets come a while after its first text."""
    from selenium.webdriver.common.keys import Keys

    box = wait_for(drv, f'input[aria-label="{aria_label}"]', limit_s=limit_s)
    box.send_keys(Keys.CONTROL, "a")
    box.send_keys(value, Keys.TAB)


__all__ = [
    "CHROMEDRIVER",
    "CHROMIUM",
    "CHROMIUM_FLAGS",
    "chromium",
    "TRACES_DRAWN_JS",
    "click_button",
    "console_lines",
    "free_port",
    "have_browser",
    "main_text",
    "nav_link",
    "open_page",
    "set_number",
    "settle",
    "streamlit_server",
    "wait_for",
    "wait_drawn",
    "wait_healthy",
]
