"""Lazy package exports (PEP 562), so that importing a package's CLI registrar
or a light submodule does not import pandas and friends."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_exports(package: str, names: Mapping[str, str], namespace: dict[str, Any]) -> Callable[[str], Any]:
    """A module ``__getattr__`` importing ``name`` from ``package.<names[name]>`` on first use.

    Use as ``__getattr__ = lazy_exports(__name__, _EXPORTS, globals())`` with the package's table
    named ``_EXPORTS`` (name -> submodule), and import every name of that table once more under
    ``if TYPE_CHECKING:`` as ``from .api import replay as replay``: type checkers see the real
    types (a module ``__getattr__`` alone gives them ``Any``) and nothing is imported at run time.
    ``tests/test_typing.py`` checks that the two lists agree.
    """

    def __getattr__(name: str) -> Any:
        module = names.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{module}"), name)
        namespace[name] = value
        return value

    return __getattr__
