"""Each metrics test reads logs through a private cache folder."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("UUVLAB_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))
