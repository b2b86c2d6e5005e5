"""The manual cannot drift from the code.

- Every "DESIGN n" / "DESIGN n.m" citation in the code resolves to a numbered section
  of docs/design.md (and the numbered sections the code relies on are all there).
- docs/metrics.md lists exactly the figures of ``uuvlab.metrics`` ``FIGURE_NAMES``, in
  order, and names no figure-like identifier that does not exist.
- README.md stays the front door (at most 200 lines); every relative link in README.md
  and docs/*.md points to a file that exists (and an anchor, to a heading there); every
  ``uuvlab.*`` name and repository path the docs spell in inline code exists.
- The topic-map example of docs/logs.md is a valid map.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
DOCS = REPO / "docs"
DESIGN = DOCS / "design.md"
README = REPO / "README.md"
CODE_DIRS = ("uuvlab", "app", "tests", "bench", "scripts")
MANUAL = [README, *sorted(DOCS.glob("*.md"))]

# "DESIGN 7", "DESIGN 3.1", "DESIGN.md section 4", "DESIGN 3.4 and 4", "docs/design.md section 2"
CITATION = re.compile(
    r"(?:\bDESIGN(?:\.md)?|docs/design\.md),?\s+(?:sections?\s+|§\s*)?"
    r"(\d+(?:\.\d+)?(?:\s*(?:,|/|and|&)\s*\d+(?:\.\d+)?)*)"
)
SECTION_HEADING = re.compile(r"^#{2,4}\s+(\d+(?:\.\d+)*)\.?\s", re.M)
# The sections the code's docstrings were written against (issue 11: keep the numbers).
REQUIRED_SECTIONS = {"1", "2", "3", "3.1", "3.2", "3.3", "3.4", "4", "5", "6", "7"}

LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
FENCE = re.compile(r"^```.*?^```", re.M | re.S)
INLINE_CODE = re.compile(r"`([^`\n]+)`")
REPO_TOP = ("uuvlab/", "app/", "tests/", "bench/", "scripts/", "datasets/", "docs/")
# Spelt in the docs on purpose although absent from a clone: announced, generated or ignored.
NOT_IN_A_CLONE = {"uuvlab.duckdb", "tests/artifacts/"}
#: what the suite itself makes (screenshots of the browser tests): named in the manual, absent from a clone
MADE_BY_TESTS = ("tests/artifacts/",)


def _design_sections() -> set[str]:
    return set(SECTION_HEADING.findall(DESIGN.read_text(encoding="utf-8")))


def _citations() -> list[tuple[str, int, str]]:
    found = []
    for top in CODE_DIRS:
        for path in sorted((REPO / top).rglob("*.py")):
            if ".venv" in path.parts:
                continue
            text = path.read_text(encoding="utf-8", errors="replace")
            for m in CITATION.finditer(text):
                line = text.count("\n", 0, m.start()) + 1
                for number in re.split(r"\s*(?:,|/|and|&)\s*", m.group(1)):
                    found.append((str(path.relative_to(REPO)), line, number))
    return found


def test_design_keeps_its_section_numbers() -> None:
    missing = REQUIRED_SECTIONS - _design_sections()
    assert not missing, f"docs/design.md lost sections {sorted(missing)} that the code cites"


def test_every_design_citation_resolves() -> None:
    citations = _citations()
    assert len(citations) >= 10, "the citation pattern found (almost) nothing: is it still right?"
    sections = _design_sections()
    unresolved = [f"{path}:{line}: DESIGN {n}" for path, line, n in citations if n not in sections]
    assert not unresolved, "citations with no section in docs/design.md:\n" + "\n".join(unresolved)


# --- metrics.md against FIGURE_NAMES ---------------------------------------------------------


def _figure_names() -> tuple[str, ...]:
    import uuvlab.metrics

    return tuple(uuvlab.metrics.FIGURE_NAMES)


def _metrics_text() -> str:
    return (DOCS / "metrics.md").read_text(encoding="utf-8")


def _figure_table() -> list[str]:
    text = _metrics_text()
    section = text.split("\n## Every figure", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"^\|\s*`([a-z0-9_]+)`\s*\|", section, re.M)


def test_metrics_doc_lists_exactly_the_figures_in_order() -> None:
    documented = _figure_table()
    names = _figure_names()
    missing = [n for n in names if n not in documented]
    extra = [n for n in documented if n not in names]
    assert not missing, f"figures of FIGURE_NAMES not in docs/metrics.md: {missing}"
    assert not extra, f"docs/metrics.md describes figures that do not exist: {extra}"
    assert len(documented) == len(set(documented)), "a figure is described twice"
    assert documented == list(names), "docs/metrics.md lists the figures in another order than FIGURES"


def _known_names() -> set[str]:
    """Every snake_case name metrics.md may spell besides a figure: settings, columns, series."""
    from uuvlab.logs import columns
    from uuvlab.metrics import ScoreSettings, Thresholds, Window
    from uuvlab.metrics.deviation import SERIES_COLUMNS

    known = {f.name for cls in (Thresholds, ScoreSettings, Window) for f in dataclasses.fields(cls)}
    known |= set(SERIES_COLUMNS) | set(columns.TABLES) | {c for table in columns.TABLES.values() for c in table}
    known |= {
        "in_window",
        "engaged",
        "not_evaluated",
        "alpha3_deg",
        "rerun_alpha3",
        "score_run",
        "open_loop_table6",
        "fmt_value",
    }
    known |= {"to_pandas", "to_dict", "with_tables", "initial_target_heading_deg", "runs"}
    return known


def test_metrics_doc_names_nothing_that_does_not_exist() -> None:
    text = FENCE.sub("", _metrics_text())
    spelt = {w for span in INLINE_CODE.findall(text) for w in re.findall(r"\b[a-z][a-z0-9]*(?:_[a-z0-9]+)+\b", span)}
    unknown = sorted(spelt - set(_figure_names()) - _known_names())
    assert not unknown, f"docs/metrics.md names what is neither a figure nor a known setting/column: {unknown}"


# --- README and links --------------------------------------------------------------------------


def test_readme_is_the_front_door() -> None:
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 200, f"README.md has {len(lines)} lines; the manual belongs in docs/"


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"`", "", heading.strip().lower())
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    text = FENCE.sub("", path.read_text(encoding="utf-8"))
    return {_slug(h) for h in re.findall(r"^#{1,6}\s+(.+?)\s*#*\s*$", text, re.M)}


@pytest.mark.parametrize("doc", MANUAL, ids=lambda p: str(p.relative_to(REPO)))
def test_relative_links_point_to_files_that_exist(doc: Path) -> None:
    text = FENCE.sub("", doc.read_text(encoding="utf-8"))
    broken = []
    for target in LINK.findall(text):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I):  # http:, https:, mailto:
            continue
        file_part, _, anchor = target.partition("#")
        dest = (doc.parent / file_part).resolve() if file_part else doc
        if not dest.exists():
            broken.append(f"{target}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in _anchors(dest):
            broken.append(f"{target}: no heading #{anchor} in {dest.name}")
    assert not broken, f"{doc.name}: broken links:\n" + "\n".join(broken)


def _inline_words(doc: Path) -> set[str]:
    text = FENCE.sub("", doc.read_text(encoding="utf-8"))
    words = set()
    for span in INLINE_CODE.findall(text):
        for word in re.split(r"[\s|,;]+", span):
            word = re.sub(r"\(.*$", "", word).rstrip(".:)")  # a call's arguments, a sentence's stop
            if word.startswith("uuvlab.") or word.startswith(REPO_TOP):
                words.add(word)
    return words


def _name_exists(name: str) -> bool:
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        module = ".".join(parts[:i])
        try:
            spec = importlib.util.find_spec(module)
        except (ImportError, ValueError):
            spec = None
        if spec is None:
            continue
        if i == len(parts):
            return True
        obj = importlib.import_module(module)
        for attr in parts[i:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


def _path_exists(word: str) -> bool:
    if any(c in word for c in "<>{}"):  # a placeholder, not a path
        return True
    if any(c in word for c in "*?["):
        return any(REPO.glob(word.rstrip("/")))
    return (REPO / word).exists()


@pytest.mark.parametrize("doc", MANUAL, ids=lambda p: str(p.relative_to(REPO)))
def test_names_and_paths_in_the_manual_exist(doc: Path) -> None:
    stale = []
    for word in sorted(_inline_words(doc) - NOT_IN_A_CLONE):
        if word.startswith(MADE_BY_TESTS):
            continue
        ok = _name_exists(word) if word.startswith("uuvlab.") else _path_exists(word)
        if not ok:
            stale.append(word)
    assert not stale, f"{doc.name} names modules, objects or paths that do not exist: {stale}"


def test_the_topic_map_example_is_valid() -> None:
    from uuvlab.logs.topicmap import parse_map

    text = (DOCS / "logs.md").read_text(encoding="utf-8").split("\n## Topic maps", 1)[1]
    toml = re.search(r"```toml\n(.*?)```", text, re.S)
    assert toml is not None, "docs/logs.md lost its topic-map example"
    m = parse_map(toml.group(1))
    assert {s.signal for s in m.sources} == {"heading", "target", "ranges", "plan", "control", "thrusters", "config"}
    assert parse_map(m.to_toml()).sources == m.sources
