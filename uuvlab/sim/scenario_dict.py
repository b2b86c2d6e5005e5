"""A scenario's values to strict JSON (``Scenario.to_dict``) and back to the types it holds (``from_dict``)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from .sensors import CompassModel, SonarModel
from .vehicle import VehicleParams

_NESTED: dict[str, type] = {"sonar": SonarModel, "compass": CompassModel, "vehicle": VehicleParams}
_PAIRS = ("legs", "target_changes", "controller_overrides")


def jsonable(value: Any) -> Any:
    """Tuples to lists, non-finite floats to strings, so json.dumps stays strict JSON."""
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


def _restore(value: Any) -> Any:
    """The inverse of ``jsonable`` for one scalar: "inf" / "-inf" / "nan" strings back to floats."""
    if isinstance(value, str) and value in ("inf", "-inf", "nan"):
        return float(value)
    return value


def field_value(key: str, value: Any) -> Any:
    """One recorded scenario field as the dataclass holds it (nested models, tuples of pairs)."""
    if key in _NESTED:
        model = _NESTED[key]
        if not isinstance(value, Mapping):
            raise ValueError(f"{key} is not an object")
        inner = {k: tuple(v) if isinstance(v, list) else _restore(v) for k, v in value.items()}
        return model(**inner)
    if key in _PAIRS:
        if key == "controller_overrides":
            return tuple((str(k), v) for k, v in value)
        return tuple((float(_restore(a)), float(_restore(b))) for a, b in value)
    return _restore(value)
