"""One source of truth: the layers and extras the docs list are pyproject.toml's.

- The layer lists of README.md, docs/design.md and docs/development.md are the
  ``uuvlab layers`` import-linter contract, bottom to top, side-by-side names included.
- docs/development.md's extras table names each extra of ``[project.optional-dependencies]``
  with exactly its packages.
- app/streamlit_app.py's docstring names (and counts) the pages it registers.
"""

from __future__ import annotations

import ast
import re
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
Layers = list[frozenset[str]]


def contract_layers() -> Layers:
    """The layers contract, bottom to top, each layer the set of its modules."""
    (contract,) = [c for c in PYPROJECT["tool"]["importlinter"]["contracts"] if c["name"] == "uuvlab layers"]
    return [frozenset(n.strip() for n in re.split(r"[|:]", layer)) for layer in reversed(contract["layers"])]


def _between(text: str, start: str, end: str) -> str:
    i = text.index(start) + len(start)
    return text[i : text.index(end, i)]


def readme_layers() -> Layers:
    """README: "from the bottom up: `onboard` < `errors` / `lazy` < ..." (names without ``uuvlab.``)."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    chain = _between(text, "Dependencies point one way, from the bottom up:", "`make lint`")
    chain = chain.rsplit(".", 1)[0]  # the sentence ends where the next one (`make lint` ...) begins
    return [
        frozenset(n if n == "app" else f"uuvlab.{n}" for n in re.findall(r"`([\w.]+)`", part))
        for part in chain.split("<")
    ]


def design_layers() -> Layers:
    """design.md: the code block after "The layers, from the bottom up", one layer a line."""
    text = (REPO / "docs" / "design.md").read_text(encoding="utf-8")
    block = _between(_between(text, "The layers, from the bottom up", "make lint"), "```\n", "```")
    layers = []
    for line in block.splitlines():
        if not line.startswith("uuvlab."):
            continue  # the continuation of a line's comment
        names = re.split(r"\s{2,}", line, maxsplit=1)[0]  # what follows two spaces is a comment
        layer = {n.strip() for n in names.split("|")}
        if "app/ beside them" in line:
            layer.add("app")
        layers.append(frozenset(layer))
    return layers


def development_layers() -> Layers:
    """development.md: "The layers, bottom to top: `a` < `b | c` < ... ." (contract 1)."""
    text = (REPO / "docs" / "development.md").read_text(encoding="utf-8")
    chain = _between(text, "The layers, bottom to top:", "A module imports")
    return [
        frozenset(n.strip() for n in "".join(re.findall(r"`([^`]+)`", part)).split("|")) for part in chain.split("<")
    ]


def test_the_layers_the_docs_list_are_the_contract() -> None:
    want = contract_layers()
    assert readme_layers() == want
    assert design_layers() == want
    assert development_layers() == want


def _dist(requirement: str) -> str:
    """A requirement's distribution name, normalised (``dask[distributed]>=2024.1`` -> ``dask``)."""
    return re.sub(r"[-_.]+", "-", re.split(r"[\[<>=~!; ]", requirement.strip(), maxsplit=1)[0]).lower()


def test_the_extras_table_is_pyproject() -> None:
    extras = PYPROJECT["project"]["optional-dependencies"]
    text = (REPO / "docs" / "development.md").read_text(encoding="utf-8")
    rows = {}
    for m in re.finditer(r"^\| `\[(\w+)\]` \| ([^|]*) \|", text, re.M):
        cell = re.sub(r"`\[\w+\]`( \+)?", "", m.group(2))  # "`[analysis]` + duckdb, ..." -> its own packages
        cell = re.sub(r"\([^)]*\)", "", cell)
        named = {_dist(p) for p in cell.split(",") if p.strip() and "all of the above" not in p}
        rows[m.group(1)] = named
    assert set(rows) == set(extras)
    for extra, requirements in extras.items():
        own = {_dist(r) for r in requirements if _dist(r) != "uuvlab"}
        assert rows[extra] == own, extra


def test_the_entry_script_names_the_pages_it_registers() -> None:
    path = REPO / "app" / "streamlit_app.py"
    tree = ast.parse(path.read_text(encoding="utf-8"))
    titles = [
        kw.value.value
        for node in ast.walk(tree)
        if isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "Page"
        for kw in node.keywords
        if kw.arg == "title" and isinstance(kw.value, ast.Constant)
    ]
    doc = ast.get_docstring(tree) or ""
    words = {3: "three", 4: "four", 5: "five", 6: "six", 7: "seven", 8: "eight"}
    assert len(titles) >= 3
    assert f"{words[len(titles)].capitalize()} pages" in doc, doc
    assert all(t in doc for t in titles), (titles, doc)
