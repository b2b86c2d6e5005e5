"""Controller configuration: frozen dataclasses with the paper's defaults.

Every dataclass validates itself on construction and raises ``ConfigError``
naming the offending key; ``ControllerConfig.from_dict`` adds the section
prefix (``"pid.kp"``), so a bad value in a JSON file is found at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, Dict, Mapping, Optional, Tuple

from .errors import ConfigError

# Field kinds understood by the validator.
_FLOAT = "float"
_INT = "int"
_STR = "str"
_OPT_FLOAT = "optional float"


def _spec(
    default: Any,
    kind: str,
    *,
    lo: Optional[float] = None,
    lo_open: bool = False,
    hi: Optional[float] = None,
    hi_open: bool = False,
    choices: Tuple[str, ...] = (),
) -> Any:
    """A dataclass field carrying its own validation rule."""
    return field(
        default=default,
        metadata={
            "kind": kind,
            "lo": lo,
            "lo_open": lo_open,
            "hi": hi,
            "hi_open": hi_open,
            "choices": choices,
        },
    )


def _check_value(key: str, value: Any, meta: Mapping[str, Any]) -> Any:
    """Check one value against its field rule; return it normalised."""
    kind = meta["kind"]
    if kind == _OPT_FLOAT and value is None:
        return None
    if kind in (_FLOAT, _OPT_FLOAT):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(key, f"expected a number, got {type(value).__name__} {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(key, f"expected a finite number, got {value!r}")
    elif kind == _INT:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(key, f"expected an integer, got {type(value).__name__} {value!r}")
    elif kind == _STR:
        if not isinstance(value, str):
            raise ConfigError(key, f"expected a string, got {type(value).__name__} {value!r}")
        if meta["choices"] and value not in meta["choices"]:
            raise ConfigError(key, f"{value!r} is not one of {', '.join(meta['choices'])}")
        return value
    lo, hi = meta["lo"], meta["hi"]
    if lo is not None and (value < lo or (meta["lo_open"] and value == lo)):
        bound = ">" if meta["lo_open"] else ">="
        raise ConfigError(key, f"must be {bound} {lo:g}, got {value!r}")
    if hi is not None and (value > hi or (meta["hi_open"] and value == hi)):
        bound = "<" if meta["hi_open"] else "<="
        raise ConfigError(key, f"must be {bound} {hi:g}, got {value!r}")
    return value


def _validate(obj: Any) -> None:
    """Validate every field of a config dataclass in place (frozen-safe)."""
    for f in fields(obj):
        value = _check_value(f.name, getattr(obj, f.name), f.metadata)
        object.__setattr__(obj, f.name, value)


def _from_mapping(cls: Any, data: Any, prefix: str) -> Any:
    """Build one config section from a mapping, naming bad keys with ``prefix``."""
    if not isinstance(data, Mapping):
        raise ConfigError(prefix, f"expected a table of settings, got {type(data).__name__}")
    names = {f.name for f in fields(cls)}
    for key in data:
        if key not in names:
            raise ConfigError(f"{prefix}.{key}", "unknown key")
    try:
        return cls(**data)
    except ConfigError as err:
        raise err.under(prefix) from None


@dataclass(frozen=True)
class PlannerConfig:
    """Heading planner settings (DESIGN 3.1).

    ``probe_lateral_offset_m`` is the distance from the hull's centreline to
    each probe's face; it matters only where the offset is taken from one side
    and R (the paper abstracts the vehicle as a line, so it defaults to 0).
    """

    probe_separation_m: float = _spec(0.40, _FLOAT, lo=0.0, lo_open=True)
    tunnel_half_width_m: float = _spec(3.25, _FLOAT, lo=0.0, lo_open=True)
    planning_distance_m: float = _spec(10.0, _FLOAT, lo=0.0, lo_open=True)
    min_range_m: float = _spec(0.2, _FLOAT, lo=0.0)
    max_range_m: float = _spec(10.0, _FLOAT, lo=0.0, lo_open=True)
    max_age_s: float = _spec(0.5, _FLOAT, lo=0.0, lo_open=True)
    rule: str = _spec("geometric", _STR, choices=("geometric", "paper"))
    offset_source: str = _spec("both", _STR, choices=("both", "right", "left"))
    probe_lateral_offset_m: float = _spec(0.0, _FLOAT, lo=0.0)

    def __post_init__(self) -> None:
        _validate(self)
        if self.max_range_m <= self.min_range_m:
            raise ConfigError(
                "max_range_m", f"must exceed min_range_m ({self.min_range_m:g}), got {self.max_range_m!r}"
            )
        if self.planning_distance_m <= self.probe_separation_m:
            raise ConfigError("planning_distance_m", f"must exceed probe_separation_m ({self.probe_separation_m:g})")


@dataclass(frozen=True)
class PidConfig:
    """Heading PID settings (DESIGN 3.2, Table 5 gains; error in deg, output in N·m).

    ``integral_limit`` bounds the integral term in N·m. ``output_limit_nm`` of
    None means "what the allocator can deliver" (filled in by the controller).
    ``derivative_filter_hz`` of 0 disables the derivative filter.
    ``output_scale`` multiplies all three terms: the documented knob for a
    plant whose moment scale differs from the paper's, instead of retuning
    Table 5 silently.
    """

    kp: float = _spec(0.530, _FLOAT, lo=0.0)
    ki: float = _spec(0.400, _FLOAT, lo=0.0)
    kd: float = _spec(0.175, _FLOAT, lo=0.0)
    integral_limit: float = _spec(10.0, _FLOAT, lo=0.0)
    output_limit_nm: Optional[float] = _spec(None, _OPT_FLOAT, lo=0.0, lo_open=True)
    max_dt_s: float = _spec(0.5, _FLOAT, lo=0.0, lo_open=True)
    derivative_filter_hz: float = _spec(0.0, _FLOAT, lo=0.0)
    output_scale: float = _spec(1.0, _FLOAT, lo=0.0, lo_open=True)

    def __post_init__(self) -> None:
        _validate(self)


@dataclass(frozen=True)
class AllocatorConfig:
    """Thrust allocation settings (DESIGN 3.3, Eqs. 9-12)."""

    thruster_angle_deg: float = _spec(45.0, _FLOAT, lo=0.0, lo_open=True, hi=90.0, hi_open=True)
    moment_arm_m: float = _spec(0.19, _FLOAT, lo=0.0, lo_open=True)
    max_thrust_n: float = _spec(45.0, _FLOAT, lo=0.0, lo_open=True)
    reduction_k: float = _spec(0.5, _FLOAT, lo=0.0, lo_open=True, hi=1.0, hi_open=True)
    mode: str = _spec("paper", _STR, choices=("paper", "exact"))
    max_reductions: int = _spec(60, _INT, lo=1)

    def __post_init__(self) -> None:
        _validate(self)

    @property
    def max_yaw_moment_nm(self) -> float:
        """The largest |N| the four thrusters can give with no surge or sway."""
        return 4.0 * self.moment_arm_m * self.max_thrust_n


_SECTIONS = (("planner", PlannerConfig), ("pid", PidConfig), ("allocator", AllocatorConfig))


@dataclass(frozen=True)
class ControllerConfig:
    """Everything the onboard ``HeadingController`` needs.

    ``initial_target_heading_deg`` of None means: until a target arrives, hold
    the first compass heading seen.
    """

    planner: PlannerConfig = field(default_factory=PlannerConfig)
    pid: PidConfig = field(default_factory=PidConfig)
    allocator: AllocatorConfig = field(default_factory=AllocatorConfig)
    cruise_surge_n: float = _spec(20.0, _FLOAT)
    initial_target_heading_deg: Optional[float] = _spec(None, _OPT_FLOAT)

    def __post_init__(self) -> None:
        for name, cls in _SECTIONS:
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(name, f"expected a {cls.__name__}")
        for f in fields(self):
            if f.metadata:
                object.__setattr__(self, f.name, _check_value(f.name, getattr(self, f.name), f.metadata))

    def to_dict(self) -> Dict[str, Any]:
        """Plain, JSON-ready nested dict; ``from_dict(to_dict())`` round-trips."""
        out: Dict[str, Any] = {}
        for name, _cls in _SECTIONS:
            section = getattr(self, name)
            out[name] = {f.name: getattr(section, f.name) for f in fields(section)}
        out["cruise_surge_n"] = self.cruise_surge_n
        out["initial_target_heading_deg"] = self.initial_target_heading_deg
        return out

    @classmethod
    def from_dict(cls, data: Any) -> "ControllerConfig":
        """Build a config from a nested dict; missing keys take their defaults.

        Raises ``ConfigError`` naming the key (``"pid.kp"``) for unknown keys,
        wrong types and impossible values.
        """
        if not isinstance(data, Mapping):
            raise ConfigError("<root>", f"expected a table of settings, got {type(data).__name__}")
        kwargs: Dict[str, Any] = {}
        known = {f.name for f in fields(cls)}
        for key, value in data.items():
            if key not in known:
                raise ConfigError(str(key), "unknown key")
            section = dict(_SECTIONS).get(key)
            kwargs[key] = _from_mapping(section, value, key) if section else value
        return cls(**kwargs)

    def with_overrides(self, overrides: Mapping[str, Any]) -> "ControllerConfig":
        """A copy with single keys changed: ``{"pid.kp": 0.6, "cruise_surge_n": 15}``."""
        data = self.to_dict()
        for dotted, value in overrides.items():
            parts = str(dotted).split(".")
            node: Any = data
            for part in parts[:-1]:
                if not isinstance(node, dict) or part not in node or not isinstance(node[part], dict):
                    raise ConfigError(str(dotted), "unknown key")
                node = node[part]
            if parts[-1] not in node:
                raise ConfigError(str(dotted), "unknown key")
            node[parts[-1]] = value
        return ControllerConfig.from_dict(data)
