"""How far to trust a what-if: the baseline (recorded config, re-simulated) against the recording.

``EXACT``: every plan, control and thrust command of the baseline is IDENTICAL to the
recorded one (replay's comparison, ``uuvlab.replay.comparison``): the world is the one
the log was made in, so the what-if is what that world would have done.
``CLOSE``: not identical, but the baseline's Table 6 is within ``CLOSE_BOUNDS`` of the
recorded Table 6 and the heading RMS between baseline and recording within its bound.
``POOR``: anything else; the what-if says nothing reliable about this log.

In a reconstructed world (issue 23) CLOSE needs more than the baseline's match, which proves
little when the heading barely moved: the model's own validation (``uuvlab.resim.validation``:
plausible, excited, a held-out fit) must support it, and the answer must not swing beyond the
CLOSE bounds over the surge prior (``uuvlab.resim.priors``). A log another controller flew is
judged on the model's validation and the swing alone (its baseline is uuvlab's controller, not
the recorded one). ``reasons`` says, in words, what kept a verdict from CLOSE.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any

import numpy as np
import pandas as pd

from uuvlab.logs.angles import wrap180_array
from uuvlab.logs.model import MissionLog
from uuvlab.replay.comparison import (
    IDENTICAL,
    SIGNALS,
    ReplayVerdict,
    SignalComparison,
    align,
    compare_signal,
    recorded_signal,
    tolerance_for,
    verdict_of,
)


class CredibilityVerdict(StrEnum):
    """How far to trust a what-if (the module's docstring). A StrEnum: it equals, formats and
    serialises (JSON, the campaign store) as its plain name."""

    EXACT = "EXACT"
    CLOSE = "CLOSE"
    POOR = "POOR"


EXACT, CLOSE, POOR = CredibilityVerdict.EXACT, CredibilityVerdict.CLOSE, CredibilityVerdict.POOR

#: The three Table 6 figures (DESIGN 7), in the paper's order.
TABLE6_FIGURES: tuple[str, ...] = ("max_abs_deviation_deg", "mean_deviation_deg", "std_deviation_deg")

#: CLOSE when every |baseline - recorded| is within these (deg): a sixth of the paper's 3 deg
#: reference std for the std, a degree for the mean and a degree and a half for the peak
#: (a world that misses a bias, such as a current the compass and sonar hardly show, shifts
#: the mean: the ``estimate`` carries only the what-if's change, so such a bias cancels; on
#: pool-case-1 with its scenario removed the baseline's mean is 0.5 deg off and the estimate
#: within 0.02 deg of the scenario world's answer), and a heading RMS below the pool runs'
#: own deviation std.
CLOSE_BOUNDS: dict[str, float] = {
    "max_abs_deviation_deg": 1.5,
    "mean_deviation_deg": 1.0,
    "std_deviation_deg": 0.5,
    "heading_rms_deg": 2.0,
}


@dataclass(frozen=True)
class Credibility:
    """The verdict and the figures behind it.

    ``replay_verdict`` is replay's verdict of the baseline's commands against the
    recorded ones; ``table6_diff`` the baseline minus recorded Table 6 figures;
    ``heading_rms_deg`` the RMS heading difference at the recorded compass stamps.
    """

    verdict: CredibilityVerdict
    replay_verdict: ReplayVerdict
    signals_identical: int
    signals_compared: int
    table6_diff: dict[str, float | None]
    heading_rms_deg: float
    bounds: dict[str, float] = field(default_factory=lambda: dict(CLOSE_BOUNDS))
    #: why the verdict is not CLOSE (or EXACT), in plain sentences
    reasons: tuple[str, ...] = ()
    #: per Table 6 figure, how far the what-if's effect moves over the surge prior (max - min), deg
    surge_swing: dict[str, float] = field(default_factory=dict)
    #: "uuvlab" or "foreign" (``uuvlab.resim.world.flown_by``)
    controller: str = "uuvlab"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "reasons": list(self.reasons),
            "surge_swing": dict(self.surge_swing),
            "controller": self.controller,
            "verdict": self.verdict,
            "replay_verdict": self.replay_verdict,
            "signals_identical": self.signals_identical,
            "signals_compared": self.signals_compared,
            "table6_diff": dict(self.table6_diff),
            "heading_rms_deg": self.heading_rms_deg,
            "bounds": dict(self.bounds),
        }


def compare_commands(recorded: MissionLog, baseline: MissionLog) -> tuple[ReplayVerdict, list[SignalComparison]]:
    """Replay's verdict and per-signal comparison of the baseline's outputs against the recorded ones."""
    signals: list[SignalComparison] = []
    unmatched: dict[str, tuple[int, int]] = {}
    recorded_any = False
    for table, names in SIGNALS.items():
        rec, new = getattr(recorded, table), getattr(baseline, table)
        recorded_any = recorded_any or len(rec) > 0
        if len(rec) == 0:
            unmatched[table] = (0, len(new))
            continue
        a = align(rec, new, table)
        side = a["_side"]
        unmatched[table] = (int((side == "recorded").sum()), int((side == "rerun").sum()))
        both = a[side == "both"]
        for name in names:
            if not recorded_signal(rec, table, name):
                continue  # a link the messages gained after this log was recorded (replay's rule too)
            signals.append(
                compare_signal(both, table, name, tolerance_for({}, table, name), lambda s: f"baseline output seq {s}")
            )
    return verdict_of(signals, unmatched, recorded_any), signals


def heading_rms_deg(recorded: pd.DataFrame, baseline: pd.DataFrame) -> float:
    """RMS of wrap180(baseline - recorded) heading at the recorded compass stamps (baseline interpolated)."""
    if len(recorded) == 0 or len(baseline) == 0:
        return math.nan
    t_rec = recorded["stamp_ns"].to_numpy(np.int64)
    t_base = baseline["stamp_ns"].to_numpy(np.int64)
    h_base = baseline["heading_deg"].to_numpy(np.float64)
    h_rec = recorded["heading_deg"].to_numpy(np.float64)
    if np.array_equal(t_rec, t_base):
        diff = h_base - h_rec
    else:
        unwrapped = np.rad2deg(np.unwrap(np.deg2rad(h_base)))
        diff = np.interp(t_rec.astype(np.float64), t_base.astype(np.float64), unwrapped) - h_rec
    wrapped = wrap180_array(diff) if np.any(np.abs(diff) > 180.0) else diff
    finite = wrapped[np.isfinite(wrapped)]
    return float(np.sqrt(np.mean(finite**2))) if len(finite) else math.nan


def figure_diff(baseline: Any, recorded: Any) -> float | None:
    """baseline - recorded for one Table 6 figure; None when only one of them has it.

    A run that never arrives in the band has no Table 6 (the window is empty): when both
    lack it they agree (0.0); when one lacks it the difference is unknown, and so never
    within a CLOSE bound.
    """
    missing_b, missing_r = _missing(baseline), _missing(recorded)
    if missing_b and missing_r:
        return 0.0
    if missing_b or missing_r:
        return None
    return float(baseline) - float(recorded)


def _missing(value: Any) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def judge(
    recorded: MissionLog,
    baseline: MissionLog,
    recorded_table6: dict[str, Any],
    baseline_table6: dict[str, Any],
) -> Credibility:
    """The credibility of a re-simulation from its baseline and the recording."""
    replay_verdict, signals = compare_commands(recorded, baseline)
    diff = {k: figure_diff(baseline_table6.get(k), recorded_table6.get(k)) for k in TABLE6_FIGURES}
    rms = heading_rms_deg(recorded.heading, baseline.heading)
    identical = sum(1 for s in signals if s.identical == s.matched)
    if replay_verdict == IDENTICAL:
        verdict = EXACT
    elif (
        all((d := diff[k]) is not None and abs(d) <= CLOSE_BOUNDS[k] for k in TABLE6_FIGURES)
        and rms <= CLOSE_BOUNDS["heading_rms_deg"]
    ):
        verdict = CLOSE
    else:
        verdict = POOR
    return Credibility(verdict, replay_verdict, identical, len(signals), diff, rms)


def calibrated(cred: Credibility, validation: Any, controller: str) -> Credibility:
    """The baseline's credibility with the model's validation (a reconstructed world): CLOSE only when
    the validation supports it; a foreign controller's log judged on the validation alone."""
    if cred.verdict == EXACT or validation is None:
        return cred
    reasons: list[str] = []
    if controller == "foreign":
        reasons.append("another controller flew this log: its baseline is uuvlab's controller, not the recording")
    elif cred.verdict != CLOSE:
        reasons.append("the baseline lands outside the CLOSE bounds of the recording")
    if not validation.fits_close:
        reasons.append(f"the model's validation does not support CLOSE ({validation.describe()})")
    if controller == "foreign":
        verdict = CLOSE if validation.fits_close else POOR
        reasons = reasons[1:] if verdict == CLOSE else reasons
    else:
        verdict = CLOSE if cred.verdict == CLOSE and validation.fits_close else POOR
    return replace(cred, verdict=verdict, reasons=tuple(reasons), controller=controller)


def with_swing(cred: Credibility, swing: dict[str, float], prior: str) -> Credibility:
    """The credibility once the what-if's swing over the surge prior is known: not CLOSE where it
    exceeds a CLOSE bound (the log cannot tell which end of the prior is the vehicle's)."""
    over = [k for k in TABLE6_FIGURES if swing.get(k, 0.0) > CLOSE_BOUNDS[k]]
    if not over or cred.verdict == EXACT:
        return replace(cred, surge_swing=dict(swing))
    why = ", ".join(f"{k} by {swing[k]:.3f} deg (bound {CLOSE_BOUNDS[k]:g})" for k in over)
    reason = f"the answer swings over the {prior}: {why}"
    return replace(cred, verdict=POOR, surge_swing=dict(swing), reasons=(*cred.reasons, reason))
