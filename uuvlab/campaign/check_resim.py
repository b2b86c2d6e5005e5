"""``uuvlab check --resim``: the closed-loop Table 6 of each log within declared bounds.

Replay keeps the vehicle where the log put it; a change of the onboard code can
leave every first command close and still steer worse over the run. With
``--resim`` each log is also re-simulated in closed loop in its world
(``uuvlab.resim.resim``: the recorded scenario, or one reconstructed from the log)
with the installed onboard code and the check's ``--set`` overrides, scored as
``uuvlab score`` scores the log (its campaign.toml window), and its Table 6 checked
against the bounds of ``check.toml``:

* ``[resim]``: bounds for every log under that check.toml;
* ``[logs."NAME"] resim = {...}``: the bounds of one log (replacing the table's; with
  the entry's required ``reason``).

Bound names are those of ``campaign.toml`` ``[thresholds]`` (``max_std_deviation_deg``,
``max_abs_deviation_deg``, ``max_abs_mean_deviation_deg``, ``max_settling_time_s``,
``min_within_5deg_share``, ``max_lateral_abs_m``); only the bounds written apply. A log
with no bounds declared is re-simulated and its Table 6 shown, and the line says no
bounds were declared; a log that cannot be re-simulated is an ERROR.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uuvlab.errors import UuvlabError
from uuvlab.metrics.errors import SettingsError
from uuvlab.metrics.format import fmt_value
from uuvlab.metrics.settings import Thresholds

from .verdict import RunVerdict

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog

    from .check import LogCheck

RESIM_KEY = "resim"
_NO_BOUNDS = {f.name: None for f in fields(Thresholds)}


def parse_bounds(where: str, raw: Any) -> dict[str, float]:
    """A table of bounds, checked (names of ``Thresholds``, numbers >= 0): only those written."""
    if not isinstance(raw, Mapping):
        raise SettingsError(where, "resim: expected a table of bounds, e.g. { max_std_deviation_deg = 3.0 }")
    try:
        bounds = Thresholds.from_dict({**_NO_BOUNDS, **raw})
    except SettingsError as err:
        raise SettingsError(where, f"resim: {err}") from err
    return {k: v for k, v in bounds.to_dict().items() if v is not None}


def toml_bounds(path: Path) -> dict[str, float] | None:
    """The ``[resim]`` table of a check.toml (None when it has none); read_check_toml checked the file."""
    from .check import load_check_toml

    data = load_check_toml(path)
    raw = data.get(RESIM_KEY)
    return None if raw is None else parse_bounds(f"{path}: [resim]", raw)


def closed_loop(log: MissionLog, overrides: Mapping[str, Any], bounds: dict[str, float] | None) -> dict[str, Any]:
    """Re-simulate ``log`` with the installed code and ``overrides``; its Table 6 against ``bounds``.

    Returns the finding as data: world, credibility, the closed-loop Table 6, the
    bounds and the failed ones (sentences). Raises what ``resim`` raises (one line).
    """
    from uuvlab.resim.api import resim
    from uuvlab.resim.result import TABLE6_KEYS

    from .plan import plan_campaign

    settings = plan_campaign([str(log.meta.path)])[0].settings
    result = resim(log, overrides=dict(overrides) or None, settings=settings)
    figures = result.whatif.score.figures
    failures = [] if bounds is None else Thresholds.from_dict({**_NO_BOUNDS, **bounds}).failures(figures)
    return {
        "world": result.world.kind,
        "credibility": result.credibility.verdict,
        "table6": {k: figures[k] for k in TABLE6_KEYS},
        "bounds": bounds,
        "failures": failures,
    }


def _table6_text(t6: Mapping[str, Any]) -> str:
    return (
        f"max |e| {fmt_value(t6['max_abs_deviation_deg'])}, mean e {fmt_value(t6['mean_deviation_deg'])}, "
        f"std e {fmt_value(t6['std_deviation_deg'])} deg"
    )


def with_closed_loop(check: LogCheck, log: MissionLog, overrides: Mapping[str, Any], bounds: Any) -> LogCheck:
    """``check`` with its closed-loop finding: FAIL when a declared bound is exceeded, ERROR when
    the log cannot be re-simulated; the message says the closed-loop Table 6 either way."""
    try:
        found = closed_loop(log, overrides, bounds)
    except UuvlabError as err:
        text = " ".join(str(err).split())
        return replace(
            check, status=RunVerdict.ERROR, message=f"{check.message}; closed loop: cannot re-simulate: {text}"
        )
    where = f"closed loop ({found['world']} world, {found['credibility']}): {_table6_text(found['table6'])}"
    if bounds is None:
        return replace(check, resim=found, message=f"{check.message}; {where}, no bounds declared")
    if not found["failures"]:
        return replace(check, resim=found, message=f"{check.message}; {where}, within bounds")
    status = RunVerdict.FAIL if check.status == RunVerdict.PASS else check.status
    text = f"{check.message}; {where}: out of bounds: {'; '.join(found['failures'])}"
    return replace(check, status=status, resim=found, message=text)
