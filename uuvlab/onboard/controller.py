"""The node logic: planner, PID and allocator driven event by event (DESIGN 3.4).

No clock, no I/O, no randomness: the same events in the same order give
bit-identical outputs, on the vehicle and in replay. Every output carries the
stamp of the input that produced it and the stamps of the inputs it used.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import List, Optional, Tuple

from .allocator import ThrustAllocator
from .angles import wrap180, wrap360
from .config import ControllerConfig
from .errors import EventError
from .messages import PROBES, HeadingPlan, SonarFrame, ThrusterCommand, YawControl
from .pid import HeadingPid
from .planner import plan_heading

_PROBE_INDEX = {name: i for i, name in enumerate(PROBES)}
_PROBE_DIGIT = {name: str(i) for i, name in enumerate(PROBES)}


class SonarFrameAssembler:
    """Keeps the latest reading per probe and emits a frame when the set is complete.

    A frame is emitted when every probe has a reading newer than the last
    frame, or has been silent for longer than ``max_age_s`` (so a dead probe
    does not stop planning: the planner then sees its stale reading and drops
    it). A reading outside its own message's [min, max] window is kept as NaN:
    the probe is alive but saw no wall.
    """

    def __init__(self, max_age_s: float) -> None:
        self._max_age_ns = max_age_s * 1e9
        self.reset()

    def reset(self) -> None:
        """Forget every reading."""
        self._ranges: List[float] = [math.nan] * 4
        self._stamps: List[Optional[int]] = [None] * 4
        self._last_frame_ns: Optional[int] = None
        self._start_ns: Optional[int] = None

    def add(
        self, stamp_ns: int, probe: str, range_m: float, min_range_m: float, max_range_m: float
    ) -> Optional[SonarFrame]:
        """Store one reading; return the completed frame, if this one completes it."""
        i = _PROBE_INDEX.get(probe)
        if i is None:
            raise EventError(f"unknown probe {probe!r}; expected one of {', '.join(PROBES)}")
        self._ranges[i] = range_m if min_range_m <= range_m <= max_range_m else math.nan
        self._stamps[i] = stamp_ns
        start = self._start_ns
        if start is None:
            start = self._start_ns = stamp_ns
        last = self._last_frame_ns
        newest = max(s for s in self._stamps if s is not None)
        any_fresh = False
        for s in self._stamps:
            if s is not None and (last is None or s > last):
                any_fresh = True
            elif newest - (start if s is None else s) <= self._max_age_ns:
                return None  # this probe is still expected to report
        if not any_fresh:
            return None
        self._last_frame_ns = newest
        r = self._ranges
        # A probe that never reported counts as taken at the first reading of all.
        s0, s1, s2, s3 = self._stamps
        st = (
            start if s0 is None else s0,
            start if s1 is None else s1,
            start if s2 is None else s2,
            start if s3 is None else s3,
        )
        return SonarFrame(r[0], r[1], r[2], r[3], newest, st)


class HeadingController:
    """Planner + PID + allocator, fed by sonar, compass and target events."""

    def __init__(self, config: Optional[ControllerConfig] = None) -> None:
        self.config = config if config is not None else ControllerConfig()
        cfg = self.config
        pid_cfg = cfg.pid
        if pid_cfg.output_limit_nm is None:
            # Never ask for more yaw moment than the thrusters can give.
            pid_cfg = replace(pid_cfg, output_limit_nm=cfg.allocator.max_yaw_moment_nm)
        self._pid = HeadingPid(pid_cfg)
        self._allocator = ThrustAllocator(cfg.allocator)
        self._assembler = SonarFrameAssembler(cfg.planner.max_age_s)
        self._max_heading_age_ns = cfg.planner.max_age_s * 1e9
        self.reset()

    def reset(self) -> None:
        """Back to the state of a freshly started node."""
        self._pid.reset()
        self._assembler.reset()
        t0 = self.config.initial_target_heading_deg
        self._target: Optional[float] = None if t0 is None else wrap360(t0)
        self._heading: Optional[float] = None
        self._heading_ns: Optional[int] = None
        self._target_ns = 0
        self._order: List[str] = []  # probes of the readings consumed since the last plan
        self._plan: Optional[HeadingPlan] = None
        self._saturated = False

    @property
    def plan(self) -> Optional[HeadingPlan]:
        """The latest plan, if any."""
        return self._plan

    @property
    def target_heading_deg(self) -> Optional[float]:
        """The active target heading, if one is known."""
        return self._target

    def on_target(self, stamp_ns: int, heading_deg: float) -> None:
        """A new target heading from the operator; non-finite values are ignored."""
        if math.isfinite(heading_deg):
            self._target = wrap360(heading_deg)
            self._target_ns = stamp_ns

    def on_range(
        self, stamp_ns: int, probe: str, range_m: float, min_range_m: float, max_range_m: float
    ) -> Optional[HeadingPlan]:
        """One probe reading; returns the new plan when it completes a sonar frame.

        Which readings a frame holds depends on the order the readings come in (on the
        vehicle, one callback thread per probe topic): the plan records that order
        (``range_order``) so that replay can follow it.
        """
        frame = self._assembler.add(stamp_ns, probe, range_m, min_range_m, max_range_m)
        order = self._order
        order.append(_PROBE_DIGIT[probe])  # add() has refused an unknown probe
        if frame is None:
            return None
        consumed = "".join(order)
        order.clear()
        heading = self._heading
        heading_ns = self._heading_ns
        if heading_ns is not None and frame.stamp_ns - heading_ns > self._max_heading_age_ns:
            heading = None  # a silent compass must not steer the plan
        plan = plan_heading(
            frame,
            heading,
            self._target,
            self.config.planner,
            self._plan,
            0 if heading_ns is None else heading_ns,
            self._target_ns,
            consumed,
        )
        self._plan = plan
        return plan

    def on_heading(self, stamp_ns: int, heading_deg: float) -> Optional[Tuple[YawControl, ThrusterCommand]]:
        """One compass reading: a PID step and an allocation. None for a non-finite heading."""
        if not math.isfinite(heading_deg):
            return None
        phi = wrap360(heading_deg)
        prev_ns = self._heading_ns
        self._heading = phi
        self._heading_ns = stamp_ns
        if self._target is None:
            self._target = phi  # no target yet: hold the heading we have
        plan = self._plan
        desired = plan.desired_heading_deg if plan is not None else self._target
        error = wrap180(desired - phi)
        dt = (stamp_ns - prev_ns) * 1e-9 if prev_ns is not None else math.nan
        terms = self._pid.update(error, dt, self._saturated)
        surge = self.config.cruise_surge_n
        cmd = self._allocator.allocate(surge, 0.0, terms.output, stamp_ns)
        self._saturated = cmd.yaw_saturated
        control = YawControl(
            stamp_ns,
            0 if plan is None else plan.stamp_ns,
            desired,
            error,
            terms.output,
            surge,
            0.0,
            terms.p,
            terms.i,
            terms.d,
            self._target_ns,
        )
        return control, cmd
