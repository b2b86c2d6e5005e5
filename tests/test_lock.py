"""The lock is the environment: pyproject.toml and uv.lock agree, and uv itself is pinned by it."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "scripts"))

from uv_bootstrap import bootstrap_text  # noqa: E402 (scripts/ is not a package; path set just above)

UV = Path(sys.executable).with_name("uv")


def test_lock_satisfies_pyproject() -> None:
    """`uv lock --check` fails when a requirement of pyproject.toml is not what the lock resolved."""
    env = {**os.environ, "UV_PYTHON_DOWNLOADS": "never"}
    done = subprocess.run(
        [str(UV), "lock", "--check", "--offline", "--python", sys.executable],
        cwd=REPO,
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr


def test_uv_bootstrap_is_the_locked_uv() -> None:
    """make setup's pip step installs the very uv (version and hashes) that the lock holds."""
    assert (REPO / "scripts" / "uv-bootstrap.txt").read_text(encoding="utf-8") == bootstrap_text()


def test_every_locked_package_is_pinned_with_hashes() -> None:
    """Every third-party package in the lock has an exact version and a hash for each file."""
    lock = tomllib.loads((REPO / "uv.lock").read_text(encoding="utf-8"))
    third_party = [p for p in lock["package"] if p["name"] != "uuvlab"]
    assert len(third_party) > 50
    for p in third_party:
        assert p["version"], p["name"]
        files = [*p.get("wheels", []), *([p["sdist"]] if "sdist" in p else [])]
        assert files, p["name"]
        assert all(f["hash"].startswith("sha256:") for f in files), p["name"]


def test_bare_install_stays_dependency_free() -> None:
    """A bare `pip install uuvlab` is the onboard package and nothing else."""
    project = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert project["dependencies"] == []
    lock = tomllib.loads((REPO / "uv.lock").read_text(encoding="utf-8"))
    (root,) = [p for p in lock["package"] if p["name"] == "uuvlab"]
    assert root.get("dependencies", []) == []
    assert project["requires-python"] == lock["requires-python"]
