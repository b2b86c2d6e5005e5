"""What the real-browser tests share: the mark that skips them where Chromium is missing."""

from __future__ import annotations

import pytest

from uuvlab.devtools import browser as web

#: ``pytestmark = needs_browser`` in a module of real-browser tests
needs_browser = pytest.mark.skipif(
    not web.have_browser(),
    reason="Debian chromium / chromium-driver not installed (scripts/system-packages.txt; make setup installs them)",
)
