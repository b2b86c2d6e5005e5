"""docs/notebook.md, run cell by cell as a reader would in Jupyter, its shown outputs checked.

Every ```python block runs in order in one namespace from the repository's root.
An expression statement ending in ``# -> VALUE`` must have ``repr() == VALUE``
(the page's outputs are the real ones); a bare expression that is a Plotly figure
(what a Jupyter cell's last line draws) is rendered through Plotly's own
``plotly_mimetype`` renderer, the bundle JupyterLab displays, and must hold drawn
traces. Lighter than executing a notebook with nbclient (no kernel, no Jupyter
packages in the test extra) and the same code: the cells are the page's blocks.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import plotly.graph_objects as go
import plotly.io as pio

REPO = Path(__file__).resolve().parents[2]
PAGE = REPO / "docs" / "notebook.md"
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)
SHOWN = re.compile(r"#\s*->\s*(.+?)\s*$")
MIME = "application/vnd.plotly.v1+json"


def _cells() -> list[str]:
    return BLOCK.findall(PAGE.read_text(encoding="utf-8"))


def _drawn_traces(fig: go.Figure) -> int:
    """Traces of the figure Jupyter would draw with at least one point (read from the display bundle)."""
    bundle = fig._repr_mimebundle_()
    assert MIME in bundle, sorted(bundle)
    return sum(1 for t in bundle[MIME]["data"] if t.get("x") and t.get("y"))  # a list or typed-array dict


def test_every_cell_runs_and_shows_what_the_page_says(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(REPO)
    monkeypatch.setenv("UUVLAB_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(pio.renderers, "default", "plotly_mimetype")
    cells = _cells()
    assert len(cells) >= 6
    namespace: dict[str, object] = {"__name__": "__notebook__"}
    checked, drawn = 0, 0
    for i, cell in enumerate(cells):
        lines = cell.splitlines()
        for node in ast.parse(cell).body:
            where = f"cell {i + 1}, line {node.lineno}: {lines[node.lineno - 1].strip()[:80]}"
            if not isinstance(node, ast.Expr):
                exec(compile(ast.Module([node], []), PAGE.name, "exec"), namespace)
                continue
            value = eval(compile(ast.Expression(node.value), PAGE.name, "eval"), namespace)
            shown = SHOWN.search(lines[node.end_lineno - 1])
            if shown is not None:
                assert repr(value) == shown.group(1), where
                checked += 1
            elif isinstance(value, go.Figure):
                assert _drawn_traces(value) > 0, where
                drawn += 1
    assert checked >= 15 and drawn == 4
