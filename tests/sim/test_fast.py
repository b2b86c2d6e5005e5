"""The simulator's fast helpers give the same bits as the helpers they stand in for."""

from __future__ import annotations

import math
import struct

from hypothesis import example, given
from hypothesis import strategies as st

from uuvlab.logs.contract import RangeReading, float32
from uuvlab.onboard import AllocatorConfig, wrench
from uuvlab.sim.fast import RangeMaker, WrenchOf, float32_fast

FLT_MAX = struct.unpack("<f", b"\xff\xff\x7f\x7f")[0]


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


@given(st.floats(allow_nan=False) | st.floats(min_value=-1e-38, max_value=1e-38))
@example(FLT_MAX)
@example(FLT_MAX * (1 + 2**-25))  # rounds down to FLT_MAX
@example(FLT_MAX * (1 + 2**-23))  # rounds to inf
@example(-1e39)
@example(math.inf)
@example(-math.inf)
@example(1.0 + 2**-24)  # a tie: to even
@example(-0.0)
def test_float32_fast_is_float32(x: float) -> None:
    assert _bits(float32_fast(x)) == _bits(float32(x))


@given(st.floats(allow_nan=False), st.sampled_from(["bow_right", "stern_left"]), st.integers(0, 2**62))
def test_range_maker_makes_the_reading_the_dataclass_makes(range_m: float, probe: str, stamp: int) -> None:
    maker = RangeMaker(0.2, 10.0, 0.1)
    fast, slow = maker.make(stamp, probe, range_m), RangeReading(stamp, probe, range_m, 0.2, 10.0, 0.1)
    assert fast == slow and repr(fast) == repr(slow)
    assert [_bits(getattr(fast, f)) for f in ("range_m", "min_range_m", "max_range_m", "field_of_view_rad")] == [
        _bits(getattr(slow, f)) for f in ("range_m", "min_range_m", "max_range_m", "field_of_view_rad")
    ]


_thrust = st.floats(min_value=-50.0, max_value=50.0) | st.just(-0.0) | st.just(0.0)


@given(st.tuples(_thrust, _thrust, _thrust, _thrust), st.floats(min_value=1.0, max_value=89.0))
@example((0.0, -0.0, 0.0, -0.0), 45.0)
@example((-0.0, -0.0, -0.0, -0.0), 45.0)
def test_wrench_of_is_wrench(thrust: tuple[float, float, float, float], angle: float) -> None:
    cfg = AllocatorConfig(thruster_angle_deg=angle)
    assert [_bits(v) for v in WrenchOf(cfg)(thrust)] == [_bits(v) for v in wrench(thrust, cfg)]
