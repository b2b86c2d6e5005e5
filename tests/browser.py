"""What the real-browser tests share: the mark that skips them where Chromium is missing."""

from __future__ import annotations

import pytest

from uuvlab.devtools import browser as web

#: ``pytestmark = needs_browser`` in a module of real-browser tests: marked ``browser`` (so that
#: ``make test-fast`` leaves them out), kept on one xdist worker (two Chromiums and two dashboards
#: at once on a two-core machine only slow each other down), skipped where Chromium is missing
#: (under ``CI=true`` such a skip fails the run: ``make setup`` installs it)
needs_browser = [
    pytest.mark.browser,
    pytest.mark.xdist_group("browser"),
    pytest.mark.skipif(
        not web.have_browser(),
        reason="Debian chromium / chromium-driver not installed (scripts/system-packages.txt; make setup installs them)",
    ),
]
