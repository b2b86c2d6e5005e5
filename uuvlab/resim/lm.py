"""Levenberg-Marquardt's damping schedule, shared by the yaw fits (yawfit.py)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

P = TypeVar("P")
F = TypeVar("F")


def levenberg_marquardt(
    propose: Callable[[P, F, float], P],
    evaluate: Callable[[P], tuple[float, F]],
    params: P, fit: F, sse: float, rtol: float, iterations: int,
) -> tuple[P, F, float]:  # fmt: skip
    """The damping schedule both fits share: ``propose(params, fit, lam)`` a step, ``evaluate`` its
    (sse, fit); a step is taken when it lowers the sse (lam / 10), refused otherwise (lam x 10);
    stops on a relative gain under ``rtol``, lam above 1e8, or after ``iterations``."""
    lam = 1e-3
    for _ in range(iterations):
        cand = propose(params, fit, lam)
        sse2, fit2 = evaluate(cand)
        if sse2 < sse:
            done = sse - sse2 < rtol * sse
            params, fit, sse, lam = cand, fit2, sse2, max(lam / 10.0, 1e-9)
            if done:
                break
        else:
            lam *= 10.0
            if lam > 1e8:
                break
    return params, fit, sse
