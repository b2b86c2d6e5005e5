"""The size guide of docs/development.md: no module over ~500 lines, no function over ~60, without its reason."""

from __future__ import annotations

import importlib.util
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_long_modules_and_functions_say_why(capsys) -> None:
    spec = importlib.util.spec_from_file_location("sizes", REPO / "scripts" / "sizes.py")
    assert spec is not None and spec.loader is not None
    sizes = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(sizes)
    code = sizes.main([])
    assert code == 0, "over the guide without a 'Long because' in the docstring:\n" + capsys.readouterr().out
