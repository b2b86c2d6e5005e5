"""The top-level ``uuvlab`` command: what a bare install (the vehicle's package only) says."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CASE1 = REPO / "datasets" / "paper" / "case-1.bag"

# None in sys.modules makes an import fail with ModuleNotFoundError naming the module,
# exactly as on a machine where the extra was never installed.
_RUN = "import sys; sys.modules[{mod!r}] = None; from uuvlab.cli import main; sys.exit(main({argv!r}))"


def _run(mod: str, argv: list[str]) -> subprocess.CompletedProcess[str]:
    code = _RUN.format(mod=mod, argv=argv)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=REPO)


def test_a_verb_without_its_extra_names_the_extra_in_one_line() -> None:
    done = _run("pyarrow", ["inspect", str(CASE1)])
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert lines == [
        "uuvlab inspect: error: needs the [analysis] extra (no module 'pyarrow'): pip install 'uuvlab[analysis]'"
    ]


def test_the_campaign_extra_is_named_for_score(tmp_path: Path) -> None:
    # A handful of files is scored in this process (IN_PROCESS_MAX_RUNS): no Dask needed.
    done = _run("distributed", ["score", str(CASE1), "--db", str(tmp_path / "x.duckdb")])
    assert done.returncode == 0, done.stderr
    # The worker pool is the [campaign] extra's.
    done = _run("distributed", ["score", str(CASE1), "--workers", "2", "--db", str(tmp_path / "y.duckdb")])
    assert done.returncode == 2, done.stderr
    assert "needs the [campaign] extra" in done.stderr and "Traceback" not in done.stderr


def test_demo_needs_nothing_but_the_onboard_package() -> None:
    done = _run("numpy", ["demo"])
    assert done.returncode == 0, done.stderr
    assert "scripted poses" in done.stdout


def test_a_missing_module_that_is_no_extra_is_an_internal_error_in_one_line() -> None:
    # Not an extra's module: a bug (a broken install), exit 3 and one line, not a traceback.
    done = _run("uuvlab.demo", ["demo"])
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 3 and len(lines) == 1, done.stderr
    assert lines[0].startswith("uuvlab demo: internal error, please report: ModuleNotFoundError")


def test_with_debug_the_internal_error_brings_its_traceback() -> None:
    done = _run("uuvlab.demo", ["--debug", "demo"])
    assert done.returncode == 3 and done.stderr.startswith("Traceback"), done.stderr
    assert done.stderr.strip().splitlines()[-1].startswith("uuvlab demo: internal error, please report")


def test_simulate_without_an_analysis_module_names_the_extra(tmp_path: Path) -> None:
    # apsw (the rosbag2 sqlite3 scan) is one of the [analysis] modules a bare install lacks
    out = tmp_path / "run.db3"
    done = _run("apsw", ["simulate", "--scenario", "pool-case-2", "--format", "ros2-sqlite3", "--out", str(out)])
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip().splitlines() == [
        "uuvlab simulate: error: needs the [analysis] extra (no module 'apsw'): pip install 'uuvlab[analysis]'"
    ]


def test_every_package_of_an_extra_is_named_by_extra_of() -> None:
    """Each package pyproject's [analysis], [campaign] and [dashboard] add is in EXTRA_OF (by an import name)."""
    import re
    import tomllib
    from importlib.metadata import packages_distributions

    from uuvlab.cli import EXTRA_OF

    extras = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    modules_of: dict[str, set[str]] = {}
    for module, dists in packages_distributions().items():
        for dist in dists:
            modules_of.setdefault(re.sub(r"[-_.]+", "-", dist).lower(), set()).add(module)
    for extra in ("analysis", "campaign", "dashboard"):
        for requirement in extras[extra]:
            name = re.split(r"[\[<>=~!; ]", requirement, maxsplit=1)[0]
            if name == "uuvlab":
                continue
            modules = modules_of.get(re.sub(r"[-_.]+", "-", name).lower(), set())
            assert modules, f"{name} of [{extra}] is not installed"
            assert any(EXTRA_OF.get(m) == extra for m in modules), (name, extra, sorted(modules))
