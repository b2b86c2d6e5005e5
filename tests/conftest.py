"""Suite-wide settings: Hypothesis is derandomised in CI, exploring locally.

CI must be deterministic (a red run for a reason unrelated to the change is a
defect of the suite), so ``CI=true`` selects a profile whose examples are
derived from each test's source; a developer's run keeps random exploration
and the example database, which is how new failures are found and then pinned
with ``@example``.
"""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", derandomize=True, database=None, print_blob=True, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("dev", print_blob=True)
settings.load_profile("ci" if os.environ.get("CI", "").lower() == "true" else "dev")


#: the workspace the test process started with (a developer's own, or none)
_PROCESS_WORKSPACE = os.environ.get("UUVLAB_WORKSPACE")


@pytest.fixture(autouse=True)
def _own_workspace(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    """Each test gets a workspace of its own, unless a wider fixture chose the one its tests share
    (a module's library, say); a test may still set ``UUVLAB_WORKSPACE`` itself.

    The CLI and the dashboard share one default results database, in the workspace; a
    test that scores without ``--db`` must neither see an earlier test's rows nor leave
    its own in the developer's ``.uuvlab-workspace/``.
    """
    if os.environ.get("UUVLAB_WORKSPACE") != _PROCESS_WORKSPACE:
        return
    monkeypatch.setenv("UUVLAB_WORKSPACE", str(tmp_path_factory.mktemp("workspace")))
