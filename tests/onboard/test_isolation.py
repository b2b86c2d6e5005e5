"""The onboard package runs on the vehicle: stdlib only, Python 3.8 syntax."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ONBOARD = Path(__file__).resolve().parents[2] / "uuvlab" / "onboard"


def test_imports_only_the_standard_library() -> None:
    code = (
        "import sys; before = set(sys.modules); import uuvlab.onboard; "
        "import json; print(json.dumps(sorted(set(sys.modules) - before)))"
    )
    out = subprocess.run(
        [sys.executable, "-I", "-c", code], capture_output=True, text=True, check=True, cwd=ONBOARD.parents[1]
    )
    loaded = json.loads(out.stdout)
    std = set(sys.stdlib_module_names)
    foreign = [m for m in loaded if m.split(".")[0] not in std and not m.startswith("uuvlab")]
    assert foreign == []
    ours = [m for m in loaded if m.startswith("uuvlab")]
    assert all(m == "uuvlab" or m.startswith("uuvlab.onboard") for m in ours), ours


def test_uuvlab_package_itself_imports_nothing() -> None:
    code = "import sys; before = set(sys.modules); import uuvlab; print(sorted(set(sys.modules) - before))"
    out = subprocess.run(
        [sys.executable, "-I", "-c", code], capture_output=True, text=True, check=True, cwd=ONBOARD.parents[1]
    )
    assert out.stdout.strip() == "['uuvlab']"


def test_python38_compatible() -> None:
    vermin = shutil.which("vermin") or str(Path(sys.executable).with_name("vermin"))
    if not Path(vermin).exists():
        pytest.fail("vermin is not installed (it is in the test extra)")
    files = sorted(str(p) for p in ONBOARD.glob("*.py"))
    out = subprocess.run(
        [vermin, "--target=3.8-", "--violations", "--no-tips", "--eval-annotations", *files],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stdout + out.stderr


def _python38() -> str | None:
    """A real Python 3.8 binary (pyenv's shims need pyenv's environment, so skip them)."""
    candidates = sorted(Path.home().glob(".pyenv/versions/3.8*/bin/python3.8"))
    found = shutil.which("python3.8")
    if found and ".pyenv/shims" not in found:
        candidates.insert(0, Path(found))
    return str(candidates[0]) if candidates else None


@pytest.mark.parametrize("rule", ["geometric", "paper"])
def test_vehicle_python_gives_bit_identical_outputs(rule: str) -> None:
    """The vehicle runs Python 3.8: the same events must give the same bits there."""
    py38 = _python38()
    if py38 is None:
        pytest.skip("no Python 3.8 interpreter on this machine (the vermin check above still holds)")
    script = str(Path(__file__).with_name("run_events.py"))
    env = {"PYTHONPATH": str(ONBOARD.parents[1]), "PATH": "/usr/bin:/bin"}
    runs = [
        subprocess.run(
            [py, script, rule], capture_output=True, text=True, check=True, env=env, cwd=ONBOARD.parents[1]
        ).stdout
        for py in (py38, sys.executable)
    ]
    assert runs[0].count("HeadingPlan(") > 100
    assert runs[0] == runs[1]
