"""The size guide of docs/development.md, checked: modules over ~500 lines, functions over ~60.

A module or function longer than that says why in its docstring, in a sentence beginning
"Long because"; this lists those that do not (path, line, name, length) and exits 1 when
there are any. ``--all`` lists the long ones that say why too.

    .venv/bin/python scripts/sizes.py [--all] [PATH ...]    # default: uuvlab app bench scripts
"""

from __future__ import annotations

import argparse
import ast
import sys
from collections.abc import Iterator
from pathlib import Path

MODULE_LINES = 500
FUNCTION_LINES = 60
REASON = "Long because"
REPO = Path(__file__).resolve().parents[1]
DEFAULT = ("uuvlab", "app", "bench", "scripts")


def _says_why(node: ast.AST) -> bool:
    doc = (
        ast.get_docstring(node, clean=True)
        if isinstance(node, ast.Module | ast.FunctionDef | ast.AsyncFunctionDef)
        else None
    )
    return doc is not None and REASON in " ".join(doc.split())


def long_ones(path: Path) -> Iterator[tuple[int, str, int, bool]]:
    """(line, name, length, says why) of the module ``path`` and each of its functions over the guide."""
    text = path.read_text(encoding="utf-8")
    tree = ast.parse(text, str(path))
    lines = len(text.splitlines())
    if lines > MODULE_LINES:
        yield 1, "(module)", lines, _says_why(tree)
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            length = (node.end_lineno or node.lineno) - node.lineno + 1
            if length > FUNCTION_LINES:
                yield node.lineno, node.name, length, _says_why(node)


def main(argv: list[str] | None = None) -> int:
    """Print the long modules and functions that do not say why (all long ones with --all); 1 if any do not."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("paths", nargs="*", default=list(DEFAULT))
    ap.add_argument("--all", action="store_true", help="list the long ones that say why too")
    args = ap.parse_args(argv)
    missing = 0
    for root in args.paths:
        base = REPO / root
        for path in sorted(base.rglob("*.py") if base.is_dir() else [base]):
            for line, name, length, why in long_ones(path):
                missing += not why
                if args.all or not why:
                    mark = "ok  " if why else "WHY?"
                    print(f"{mark} {path.relative_to(REPO)}:{line} {name} {length} lines")
    return 1 if missing else 0


if __name__ == "__main__":
    sys.exit(main())
