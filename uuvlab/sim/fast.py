"""Faster equivalents, for the simulator's event loop, of helpers it calls per message.

Each gives the same values bit for bit as the helper it stands in for (tests/sim check
them against it): the loop calls them tens of thousands of times per simulated minute.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence

from uuvlab.logs.contract import RangeReading, float32
from uuvlab.onboard.allocator import b_matrix
from uuvlab.onboard.config import AllocatorConfig

_F32 = struct.Struct("<f")
_pack, _unpack = _F32.pack, _F32.unpack


def float32_fast(value: float) -> float:
    """``uuvlab.logs.contract.float32`` without numpy: the C cast struct does, overflow to +-inf."""
    try:
        return float(_unpack(_pack(value))[0])
    except OverflowError:  # beyond float32: numpy's cast gives inf of the same sign
        return math.copysign(math.inf, value)


class RangeMaker:
    """Builds ``RangeReading`` messages of one sonar: the constant fields rounded once.

    The message is the one ``RangeReading(...)`` makes (same fields, same float32
    values); only the per-field numpy rounding of ``__post_init__`` is done here faster.
    """

    def __init__(self, min_range_m: float, max_range_m: float, field_of_view_rad: float) -> None:
        self.lo, self.hi, self.fov = float32(min_range_m), float32(max_range_m), float32(field_of_view_rad)
        self._new = object.__new__

    def make(self, stamp_ns: int, probe: str, range_m: float) -> RangeReading:
        """The reading of one probe."""
        msg: RangeReading = self._new(RangeReading)
        msg.__dict__.update(
            stamp_ns=stamp_ns,
            probe=probe,
            range_m=float32_fast(range_m),
            min_range_m=self.lo,
            max_range_m=self.hi,
            field_of_view_rad=self.fov,
        )
        return msg


class WrenchOf:
    """``uuvlab.onboard.allocator.wrench`` with B (Eq. 10) worked out once for the run's config."""

    def __init__(self, config: AllocatorConfig) -> None:
        self.rows = tuple(tuple(row) for row in b_matrix(config))

    def __call__(self, thrust_n: Sequence[float]) -> tuple[float, float, float]:
        """(Fx, Fy, N): each row summed as ``sum()`` does (from 0, left to right), for the same bits."""
        t0, t1, t2, t3 = thrust_n
        (a0, a1, a2, a3), (b0, b1, b2, b3), (c0, c1, c2, c3) = self.rows
        return (
            0 + a0 * t0 + a1 * t1 + a2 * t2 + a3 * t3,
            0 + b0 * t0 + b1 * t1 + b2 * t2 + b3 * t3,
            0 + c0 * t0 + c1 * t1 + c2 * t2 + c3 * t3,
        )
