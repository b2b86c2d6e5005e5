"""Shared fixtures of the log tests: the cache goes to a per-session temporary folder."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("UUVLAB_CACHE_DIR", str(tmp_path_factory.mktemp("uuvlab-cache")))
    yield
    mp.undo()
