"""The public API as type checkers see it (issue 22): uuvlab ships py.typed, the names of every
lazy package (uuvlab.lazy) are visible to mypy with their real types, the TYPE_CHECKING imports
that make them so cannot drift from the export tables, and at run time the packages stay lazy."""

from __future__ import annotations

import ast
import enum
import importlib
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "uuvlab"


def _lazy_packages() -> list[str]:
    """Every package whose ``__init__`` has an export table (``lazy_exports``, or written out in ``uuvlab``)."""
    found = []
    for init in sorted(PACKAGE.rglob("__init__.py")):
        if any(mark in init.read_text(encoding="utf-8") for mark in ("lazy_exports(", "_EXPORTS = {")):
            found.append(".".join(init.relative_to(REPO).parent.parts))
    return found


LAZY = _lazy_packages()


def _init(package: str) -> ast.Module:
    return ast.parse((REPO.joinpath(*package.split(".")) / "__init__.py").read_text(encoding="utf-8"))


def _table(tree: ast.Module) -> dict[str, str] | None:
    """The ``_EXPORTS = {...}`` table of a lazy ``__init__`` (name -> submodule)."""
    for node in tree.body:
        if isinstance(node, ast.Assign) and [getattr(t, "id", None) for t in node.targets] == ["_EXPORTS"]:
            table = ast.literal_eval(node.value)
            assert isinstance(table, dict)
            return table
    return None


def _type_checking_imports(tree: ast.Module) -> dict[str, str]:
    """Name -> submodule of the ``from .mod import name as name`` lines under ``if TYPE_CHECKING:``."""
    names: dict[str, str] = {}
    for node in tree.body:
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
            for stmt in node.body:
                assert isinstance(stmt, ast.ImportFrom) and stmt.level == 1 and stmt.module, ast.unparse(stmt)
                for alias in stmt.names:
                    # "x as x": the explicit re-export mypy's strict mode asks of a package
                    assert alias.asname == alias.name, ast.unparse(stmt)
                    names[alias.name] = stmt.module
    return names


def test_the_lazy_packages_are_found() -> None:
    assert {
        "uuvlab",
        "uuvlab.logs",
        "uuvlab.replay",
        "uuvlab.metrics",
        "uuvlab.campaign",
        "uuvlab.resim",
        "uuvlab.sim",
    } <= set(LAZY)


@pytest.mark.parametrize("package", LAZY)
def test_every_lazy_name_is_imported_for_type_checkers(package: str) -> None:
    tree = _init(package)
    table = _table(tree)
    assert table is not None, f"{package}: the export table is named _EXPORTS in every lazy package"
    assert _type_checking_imports(tree) == table, f"{package}: the TYPE_CHECKING imports and _EXPORTS differ"


@pytest.mark.parametrize("package", LAZY)
def test_every_lazy_name_resolves_to_its_submodule(package: str) -> None:
    table = _table(_init(package))
    assert table is not None
    module = importlib.import_module(package)
    assert sorted(module.__all__) == sorted(table)
    for name, sub in table.items():
        assert getattr(module, name) is getattr(importlib.import_module(f"{package}.{sub}"), name)


def test_the_packages_stay_lazy_at_run_time() -> None:
    """Importing uuvlab and its lazy packages imports none of the analysis libraries."""
    code = (
        "import sys, uuvlab, " + ", ".join(LAZY) + "\n"
        "print(sorted(m for m in ('pandas', 'numpy', 'pyarrow', 'duckdb', 'dask', 'numba', 'rosbags', 'mcap')"
        " if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=REPO)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_py_typed_is_shipped() -> None:
    assert (PACKAGE / "py.typed").is_file()
    pyproject = (REPO / "pyproject.toml").read_text(encoding="utf-8")
    assert re.search(r'^uuvlab = \["py\.typed"\]$', pyproject, re.M), "py.typed is not package data"


#: expression -> what its revealed type must name (a real signature, not Any).
REVEALS = {
    "uuvlab.logs.open_log": r"^def \(path: .*\) -> uuvlab\.logs\.model\.MissionLog$",
    # the top-level names (``from uuvlab import open_log``) are the same, typed
    "uuvlab.open_log": r"^def \(path: .*\) -> uuvlab\.logs\.model\.MissionLog$",
    "uuvlab.score_run": r"^def \(log: uuvlab\.logs\.model\.MissionLog.*\) -> uuvlab\.metrics\.score\.RunScore$",
    "uuvlab.logs.MissionLog": r"uuvlab\.logs\.model\.MissionLog",
    "uuvlab.replay.replay": r"^def \(log: uuvlab\.logs\.model\.MissionLog.*\) -> uuvlab\.replay\.result\.ReplayResult$",
    "uuvlab.metrics.score_run": r"^def \(log: uuvlab\.logs\.model\.MissionLog.*\) -> uuvlab\.metrics\.score\.RunScore$",
    "uuvlab.campaign.run_campaign": r"^def \(.*\) -> uuvlab\.campaign\.runner\.CampaignResult$",
    "uuvlab.resim.resim": r"^def \(log: uuvlab\.logs\.model\.MissionLog.*\) -> uuvlab\.resim\.result\.ResimResult$",
    "uuvlab.sim.simulate": r"^def \(.*\) -> uuvlab\.sim\.runner\.SimRun$",
    # the closed sets (StrEnum), through the lazy names and through the results that carry them
    "uuvlab.replay.IDENTICAL": r"^uuvlab\.replay\.comparison\.ReplayVerdict$",
    "uuvlab.replay.replay(uuvlab.logs.open_log('x.bag')).verdict": r"^uuvlab\.replay\.comparison\.ReplayVerdict$",
    "uuvlab.campaign.RunVerdict.PASS": r"uuvlab\.campaign\.verdict\.RunVerdict",
    "uuvlab.resim.resim(uuvlab.logs.open_log('x.bag'), {}).credibility.verdict": r"^uuvlab\.resim\.credibility\.CredibilityVerdict$",
}


def test_mypy_sees_the_real_types(tmp_path: Path) -> None:
    """mypy (the venv's, with the repo's strict config) reveals the lazy names' own signatures."""
    packages = sorted(set(re.findall(r"\buuvlab\.[a-z]+", " ".join(REVEALS))))
    snippet = tmp_path / "snippet.py"
    snippet.write_text(
        "".join(f"import {p}\n" for p in packages) + "".join(f"reveal_type({expr})\n" for expr in REVEALS),
        encoding="utf-8",
    )
    out = subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file", str(REPO / "pyproject.toml"), "--no-error-summary"]
        + ["--cache-dir", str(REPO / ".mypy_cache"), str(snippet)],
        capture_output=True,
        text=True,
        timeout=280,
        cwd=REPO,
    )
    revealed = {
        int(m["line"]): m["type"]
        for m in re.finditer(r':(?P<line>\d+): note: Revealed type is "(?P<type>.*)"', out.stdout)
    }
    errors = [line for line in out.stdout.splitlines() if ": error:" in line]
    assert not errors, out.stdout
    first = len(packages) + 1
    for line, (expr, pattern) in enumerate(REVEALS.items(), start=first):
        got = revealed.get(line)
        assert got is not None, f"no reveal for {expr}: {out.stdout}{out.stderr}"
        assert got != "Any", f"{expr} is Any to mypy"
        assert re.search(pattern, got), f"{expr}: {got}"


def _closed_sets() -> list[type[enum.StrEnum]]:
    from uuvlab.campaign.verdict import RunVerdict
    from uuvlab.replay.comparison import ReplayVerdict
    from uuvlab.resim.credibility import CredibilityVerdict

    return [ReplayVerdict, RunVerdict, CredibilityVerdict]


def test_the_enums_serialise_as_their_plain_values() -> None:
    """Stored rows, JSON, CSV and messages hold the strings they held before the enums."""
    for cls in _closed_sets():
        for member in cls:
            plain = member.value
            assert member == plain and hash(member) == hash(plain)
            assert str(member) == f"{member}" == f"{member}" == f"{member:<3}".strip() == "%s" % (member,) == plain  # noqa: UP031 (the old formatting, as messages use it)
            assert json.dumps({"v": member, member: [member]}) == json.dumps({"v": plain, plain: [plain]})
            assert json.dumps([member], indent=2) == json.dumps([plain], indent=2)
