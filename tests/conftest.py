"""Suite-wide settings: Hypothesis is derandomised in CI, exploring locally; CI skips nothing for a missing part.

CI must be deterministic (a red run for a reason unrelated to the change is a
defect of the suite), so ``CI=true`` selects a profile whose examples are
derived from each test's source; a developer's run keeps random exploration
and the example database, which is how new failures are found and then pinned
with ``@example``.

A skip whose reason says ``make setup`` (or ``make datasets``) installs what is missing is a
failure under ``CI=true``: CI runs on a clean machine after ``make setup``, so such a skip
means an install step is missing, and a green run that tested less is worse than a red one.
"""

from __future__ import annotations

import os
from collections.abc import Generator
from typing import Any

import pytest
from hypothesis import HealthCheck, settings

CI = os.environ.get("CI", "").lower() == "true"
#: what a skip says when a part the project installs (system packages, datasets) is missing
MISSING_PART = ("make setup", "make datasets")

settings.register_profile(
    "ci", derandomize=True, database=None, print_blob=True, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("dev", print_blob=True)
settings.load_profile("ci" if CI else "dev")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Under pytest-xdist (``--dist loadgroup``), a module's tests stay on one worker unless a
    test names its own group (``ros``, ``browser``): module-scoped fixtures (the dashboard run over
    every public log, a simulated campaign) are then built once, not once per worker."""
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::", 1)[0]))


@pytest.fixture(autouse=True)
def _keep_main_module() -> Generator[None, None, None]:
    """Give back ``sys.modules["__main__"]`` after each test: Streamlit's AppTest leaves its generated
    script there, and a later test of the same worker that spawns processes (a resim sweep with
    workers) would have each child run that script as its main module and die."""
    import sys

    main = sys.modules.get("__main__")
    yield
    if main is not None:
        sys.modules["__main__"] = main


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Generator[None, Any, Any]:
    """Under ``CI=true``, a test skipped for a missing part of the set-up fails instead."""
    report = yield
    if CI and report.skipped and isinstance(report.longrepr, tuple):
        reason = str(report.longrepr[2])
        if any(part in reason for part in MISSING_PART):
            report.outcome = "failed"
            report.longrepr = f"skipped for a missing part under CI=true (make setup must install it): {reason}"
    return report


@pytest.fixture(scope="session", autouse=True)
def _own_log_cache(tmp_path_factory: pytest.TempPathFactory) -> Generator[None, None, None]:
    """The suite's log cache is its own (per worker), never ``~/.cache/uuvlab``.

    That folder is shared by every checkout on the machine: another branch's entries (same
    CACHE_VERSION, other decoding) would be served to this one, and this run's to the
    developer. Set in ``os.environ`` so the processes the tests start inherit it too; a
    test or module may still point it elsewhere with ``monkeypatch``.
    """
    before = os.environ.get("UUVLAB_CACHE_DIR")
    os.environ["UUVLAB_CACHE_DIR"] = str(tmp_path_factory.mktemp("log-cache"))
    yield
    if before is None:
        os.environ.pop("UUVLAB_CACHE_DIR", None)
    else:
        os.environ["UUVLAB_CACHE_DIR"] = before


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
