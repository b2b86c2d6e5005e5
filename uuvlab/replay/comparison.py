"""Recorded vs re-run outputs: matched by stamp (then by order), compared per signal."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass
from enum import StrEnum
from typing import Any

import numpy as np
import pandas as pd

from uuvlab.logs import columns
from uuvlab.onboard import PROBES, wrap180

#: Inputs a plan echoes (the frame it was made from): replay feeds them, so they are not outputs.
_ECHOED = {f"{p}_{kind}" for p in PROBES for kind in ("stamp_ns", "range_m")}

#: Compared signals per table: every output column of the table (columns.py), header columns aside.
SIGNALS: dict[str, tuple[str, ...]] = {
    table: tuple(c for c in columns.TABLES[table] if c not in columns.COMMON and c not in _ECHOED)
    for table in ("plan", "control", "thrusters")
}


def recorded_signal(recorded: pd.DataFrame, table: str, signal: str) -> bool:
    """Whether the log recorded ``signal``: a field added to the messages later
    (``columns.ADDED_LATER``: target_stamp_ns, range_order) reads as its default in
    a log recorded before it, and is left out of the comparison there."""
    added = columns.ADDED_LATER.get(table, {})
    if signal not in added or signal not in recorded:
        return True
    return bool((recorded[signal] != added[signal]).any())


#: Signals that are compass angles (differences wrapped).
HEADINGS = {"desired_heading_deg", "target_heading_deg"}


class ReplayVerdict(StrEnum):
    """What a replay found. A StrEnum: it equals, formats and serialises (JSON, DuckDB, CSV) as its
    plain name, so stored rows and outputs are the strings they always were."""

    IDENTICAL = "IDENTICAL"
    WITHIN_TOLERANCE = "WITHIN_TOLERANCE"
    DIVERGED = "DIVERGED"
    NOTHING_TO_COMPARE = "NOTHING_TO_COMPARE"


IDENTICAL = ReplayVerdict.IDENTICAL
WITHIN_TOLERANCE = ReplayVerdict.WITHIN_TOLERANCE
DIVERGED = ReplayVerdict.DIVERGED
NOTHING_TO_COMPARE = ReplayVerdict.NOTHING_TO_COMPARE

_wrap = np.frompyfunc(wrap180, 1, 1)


def _rms(values: np.ndarray) -> float:
    """Root mean square of finite non-negative values, scaled so that huge ones do not overflow."""
    top = float(values.max()) if len(values) else 0.0
    if top < 1e150:  # squares cannot overflow: the plain formula, to the last bit as before
        return math.sqrt(float(np.mean(np.square(values)))) if len(values) else 0.0
    return top * math.sqrt(float(np.mean(np.square(values / top))))


@dataclass(frozen=True)
class Divergence:
    """Where a signal first left its tolerance, and the input behind it."""

    table: str
    signal: str
    t_s: float
    stamp_ns: int
    recorded: Any
    rerun: Any
    input_seq: int
    input: str


@dataclass(frozen=True)
class SignalComparison:
    """One signal of one table over every matched output."""

    table: str
    signal: str
    matched: int
    identical: int
    within_tolerance: int
    max_abs_diff: float
    rms_diff: float
    tolerance: float
    first_divergence: Divergence | None

    @property
    def name(self) -> str:
        """``table.signal``."""
        return f"{self.table}.{self.signal}"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        d = asdict(self)
        d["name"] = self.name
        return d


def _with_rank(df: pd.DataFrame) -> pd.DataFrame:
    """Sorted by stamp, with ``_k`` numbering the outputs that share a stamp (the merge key)."""
    df = df.sort_values(["stamp_ns", "seq"], kind="stable").reset_index(drop=True)
    return df.assign(_k=df.groupby("stamp_ns").cumcount())


def _by_stamp(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` in stamp order (untouched when it already is: the common case costs one pass)."""
    stamps = df["stamp_ns"].to_numpy(np.int64)
    if len(stamps) < 2 or bool(np.all(stamps[1:] >= stamps[:-1])):
        return df
    return df.sort_values(["stamp_ns", "seq"], kind="stable").reset_index(drop=True)


def align(recorded: pd.DataFrame, rerun: pd.DataFrame, table: str) -> pd.DataFrame:
    """One row per output stamp on either side: ``{signal}_recorded``, ``{signal}_rerun``,
    ``_side`` ("both", "recorded", "rerun") and the re-run input's ``seq``."""
    recorded, rerun = _by_stamp(recorded), _by_stamp(rerun)
    a_stamps = recorded["stamp_ns"].to_numpy(np.int64)
    b_stamps = rerun["stamp_ns"].to_numpy(np.int64)
    if len(a_stamps) == len(b_stamps) and np.all(a_stamps[1:] > a_stamps[:-1]) and np.array_equal(a_stamps, b_stamps):
        # The usual case: the same unique, sorted stamps on both sides; pair by position.
        data = {"stamp_ns": a_stamps, "_k": np.zeros(len(a_stamps), np.int64)}
        for name in ("t_s", "seq", *SIGNALS[table]):
            data[f"{name}_recorded"] = recorded[name].to_numpy()
            data[f"{name}_rerun"] = rerun[name].to_numpy()
        data["_side"] = np.full(len(a_stamps), "both", dtype=object)
        data["t_s"] = data["t_s_recorded"]
        return pd.DataFrame(data)
    keep = ["stamp_ns", "_k", "t_s", "seq", *SIGNALS[table]]
    a = _with_rank(recorded)[keep]
    b = _with_rank(rerun)[keep]
    merged = a.merge(b, on=["stamp_ns", "_k"], how="outer", suffixes=("_recorded", "_rerun"), indicator=True)
    merged["_side"] = (
        merged.pop("_merge").map({"both": "both", "left_only": "recorded", "right_only": "rerun"}).astype(str)
    )
    merged["t_s"] = merged["t_s_recorded"].fillna(merged["t_s_rerun"])
    return merged.sort_values(["stamp_ns", "_k"], kind="stable").reset_index(drop=True)


def _bits_equal(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Element-wise equality; floats bit for bit (NaN equals the same NaN, 0.0 is not -0.0)."""
    if a.dtype.kind == "f" and b.dtype.kind == "f":
        return np.asarray(a.astype(np.float64).view(np.int64) == b.astype(np.float64).view(np.int64), dtype=bool)
    return np.asarray(a == b, dtype=bool)


def compare_signal(
    both: pd.DataFrame, table: str, signal: str, tolerance: float, describe_input: Callable[[int], str]
) -> SignalComparison:
    """Compare one signal over the matched rows of an aligned table."""
    rec = both[f"{signal}_recorded"].to_numpy()
    new = both[f"{signal}_rerun"].to_numpy()
    n = len(both)
    if n == 0:
        return SignalComparison(table, signal, 0, 0, 0, 0.0, 0.0, tolerance, None)
    identical = _bits_equal(rec, new)
    if rec.dtype.kind == "f":
        with np.errstate(over="ignore", invalid="ignore"):  # a damaged log's 1e308s differ by inf: reported as inf
            diff = new - rec
        if signal in HEADINGS:
            far = np.abs(diff) > 180.0  # only those need wrapping (the scalar helper is slow)
            if far.any():
                diff = diff.copy()
                diff[far] = _wrap(diff[far]).astype(np.float64)
        both_nan = np.isnan(rec) & np.isnan(new)
        absdiff = np.where(both_nan, 0.0, np.abs(diff))
        absdiff = np.where(np.isnan(absdiff), np.inf, absdiff)
        within = identical | (absdiff <= tolerance)
        max_abs = float(absdiff.max())
        rms = _rms(np.where(np.isinf(absdiff), 0.0, absdiff))
    else:
        within = identical
        wrong = ~identical
        max_abs = float(wrong.any())  # 1.0 where a flag/status/link differs
        rms = float(math.sqrt(wrong.mean()))
    first = None
    if not within.all():
        i = int(np.argmin(within))
        row = both.iloc[i]
        seq = int(row["seq_rerun"])
        first = Divergence(
            table,
            signal,
            float(row["t_s"]),
            int(row["stamp_ns"]),
            _plain(rec[i]),
            _plain(new[i]),
            seq,
            describe_input(seq),
        )
    return SignalComparison(table, signal, n, int(identical.sum()), int(within.sum()), max_abs, rms, tolerance, first)


def _plain(v: Any) -> Any:
    """A numpy scalar as the Python value (for JSON and reprs)."""
    return v.item() if hasattr(v, "item") else v


def tolerance_for(tolerances: Mapping[str, float], table: str, signal: str) -> float:
    """Tolerance of a signal: ``table.signal``, then ``signal``, then ``"*"``, else 0 (exact)."""
    for key in (f"{table}.{signal}", signal, "*"):
        if key in tolerances:
            return float(tolerances[key])
    return 0.0


def verdict_of(
    signals: list[SignalComparison], unmatched: Mapping[str, tuple[int, int]], recorded_any: bool
) -> ReplayVerdict:
    """IDENTICAL / WITHIN_TOLERANCE / DIVERGED / NOTHING_TO_COMPARE."""
    if not recorded_any:
        return NOTHING_TO_COMPARE
    if any(a or b for a, b in unmatched.values()):
        return DIVERGED
    if all(s.identical == s.matched for s in signals):
        return IDENTICAL
    if all(s.within_tolerance == s.matched for s in signals):
        return WITHIN_TOLERANCE
    return DIVERGED
