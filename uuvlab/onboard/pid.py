"""Heading PID (Eq. 22) and the Ziegler-Nichols critical-proportionality rule (Table 4).

Like ArduPilot's AC_PID, the controller reads no clock: ``dt_s`` comes in as
an argument, and the caller says when the actuators are saturated so the
integral stops winding up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .config import PidConfig
from .errors import ConfigError
from .messages import PidTerms


class HeadingPid:
    """``N = kp e + ki ∫e dt + kd de/dt``, error in degrees, output in N·m."""

    def __init__(self, config: PidConfig) -> None:
        self.config = config
        self._limit = math.inf if config.output_limit_nm is None else config.output_limit_nm
        self._rc = 1.0 / (2.0 * math.pi * config.derivative_filter_hz) if config.derivative_filter_hz > 0 else 0.0
        self.reset()

    def reset(self) -> None:
        """Forget the integral, the previous error and the derivative filter."""
        self._i = 0.0
        self._prev_error = math.nan
        self._d_filtered = 0.0
        self._limited = False

    def update(self, error_deg: float, dt_s: float, saturated: bool = False) -> PidTerms:
        """One step. A ``dt_s`` that is NaN, <= 0 or > ``max_dt_s`` skips I and D.

        ``saturated``: the actuators could not deliver the last output; the
        integral then only moves when it unwinds (error against its sign).
        Its own output limit counts as saturation too.
        """
        c = self.config
        scale = c.output_scale
        p = scale * c.kp * error_deg
        d = 0.0
        if 0.0 < dt_s <= c.max_dt_s:
            if not (saturated or self._limited) or error_deg * self._i < 0.0:
                i = self._i + scale * c.ki * error_deg * dt_s
                lim = c.integral_limit
                self._i = lim if i > lim else (-lim if i < -lim else i)
            if self._prev_error == self._prev_error:  # not NaN: a previous step exists
                raw = scale * c.kd * (error_deg - self._prev_error) / dt_s
                if self._rc > 0.0:
                    self._d_filtered += dt_s / (dt_s + self._rc) * (raw - self._d_filtered)
                    d = self._d_filtered
                else:
                    d = raw
        self._prev_error = error_deg
        total = p + self._i + d
        lim = self._limit
        out = lim if total > lim else (-lim if total < -lim else total)
        self._limited = out != total
        return PidTerms(p, self._i, d, out)


@dataclass(frozen=True)
class ZieglerNicholsGains:
    """Gains from Table 4, with the proportional band and times they came from."""

    kp: float
    ki: float
    kd: float
    proportionality: float
    integral_time_s: float
    derivative_time_s: float


# Table 4: (band factor on delta_r, T_I factor on T_r, T_D factor on T_r).
_TABLE4 = {"P": (2.0, math.inf, 0.0), "PI": (2.2, 0.85, 0.0), "PID": (1.7, 0.5, 0.13)}


def ziegler_nichols(
    critical_proportionality: float, critical_period_s: float, kind: str = "PID"
) -> ZieglerNicholsGains:
    """Gains by the critical proportionality method (Table 4).

    ``critical_proportionality`` is the proportional band delta_r at which the
    loop oscillates, as a fraction (1.0 = 100 %, i.e. kp = 1); ``kp = 1/delta``,
    ``ki = kp / T_I``, ``kd = kp * T_D``.
    """
    if kind not in _TABLE4:
        raise ConfigError("kind", f"{kind!r} is not one of {', '.join(_TABLE4)}")
    if not (critical_proportionality > 0 and math.isfinite(critical_proportionality)):
        raise ConfigError("critical_proportionality", f"must be > 0, got {critical_proportionality!r}")
    if not (critical_period_s > 0 and math.isfinite(critical_period_s)):
        raise ConfigError("critical_period_s", f"must be > 0, got {critical_period_s!r}")
    band_f, ti_f, td_f = _TABLE4[kind]
    band = band_f * critical_proportionality
    kp = 1.0 / band
    ti = ti_f * critical_period_s
    td = td_f * critical_period_s
    return ZieglerNicholsGains(kp, 0.0 if math.isinf(ti) else kp / ti, kp * td, band, ti, td)
