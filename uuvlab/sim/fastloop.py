"""The closed loop at compiled speed: the same run as ``ClosedLoop``, record for record.

``ClosedLoop`` pops every event from a heap and integrates in Python; an hour costs
about ten seconds. Here what does not depend on the node is laid out once with numpy:
every sample time, every message's arrival (latencies are constants when the
scenario has no jitter), every noise draw (bulk draws give the numbers the single
draws would, stream by stream), the gust of every internal step. The world between
two compass readings (the node's only outputs that act on it) is one call into
``uuvlab.sim.kernel``; the node itself is the real ``HeadingController``, called
once per message in the order the event queue would deliver them. Outputs are
kept as columns; ``SimColumns.records()`` builds the records ``ClosedLoop`` makes.

Scenarios with recorder jitter or a target that follows a bend (their events depend
on draws or on the state) run in ``ClosedLoop``: ``supports`` says which.
"""

from __future__ import annotations

import math

import numpy as np

from uuvlab.gcpause import no_gc
from uuvlab.onboard import PROBES, ControllerConfig, HeadingController, wrap360
from uuvlab.onboard.messages import HeadingPlan, ThrusterCommand, YawControl

from . import kernel as K
from .fast import RangeMaker, WrenchOf
from .scenarios import Scenario
from .sensors import PROBE_PLACES
from .simcolumns import SimColumns, Timeline, run_config_json
from .tunnel import direction_deg, heading_unit

_NS = 1_000_000_000
# Event kinds in queue order on one nanosecond (runner: APPLY, CONSUME, TARGET, COMPASS, PROBE).
_CONSUME, _TARGET, _COMPASS, _PROBE = 1, 2, 3, 4


def _ns(t_s: np.ndarray) -> np.ndarray:
    """``runner.to_ns`` of an array: round half to even, as ``round`` does."""
    out: np.ndarray = np.rint(t_s * _NS).astype(np.int64)
    return out


def _samples(sc: Scenario, end_ns: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Compass sample times; probe sample times and probes (in ``schedule_samples``'s push order)."""
    period_c = 1.0 / sc.compass_rate_hz
    tc = _ns(np.arange(int(end_ns / _NS / period_c) + 3, dtype=np.float64) * period_c)
    tc = tc[tc <= end_ns]
    period_s = 1.0 / sc.sonar_rate_hz
    frames = _ns(np.arange(int(end_ns / _NS / period_s) + 3, dtype=np.float64) * period_s)
    frames = frames[frames <= end_ns]
    offsets = np.array([int(round((i + 0.5) * period_s / 4.0 * _NS)) for i in range(len(PROBES))], dtype=np.int64)
    tp = (frames[:, None] + offsets[None, :]).ravel()
    which = np.tile(np.arange(len(PROBES), dtype=np.int64), len(frames))
    keep = tp <= end_ns
    return tc, tp[keep], which[keep]


def timeline(sc: Scenario, samples: tuple[np.ndarray, np.ndarray, np.ndarray], published: np.ndarray,
             transport_ns: int) -> Timeline:  # fmt: skip
    """The run's static events from its ``samples`` (``_samples``); ``published``: which probe samples are sent."""
    tc, tp, which = samples
    changes = [(0, sc.target_heading_deg)] + [(int(round(t * _NS)), h) for t, h in sc.target_changes]
    tt = np.array([t for t, _h in changes], dtype=np.int64)
    nt, nc, npr = len(tt), len(tc), len(tp)
    # Generators in push order: the initial target, compass samples, probe samples, the target changes.
    g_t = np.concatenate([tt[:1], tc, tp, tt[1:]])
    g_kind = np.concatenate([[_TARGET], np.full(nc, _COMPASS), np.full(npr, _PROBE), np.full(nt - 1, _TARGET)])
    g_ref = np.concatenate([[0], np.arange(nc), np.arange(npr), np.arange(1, nt)]).astype(np.int64)
    g_order = np.lexsort((np.arange(len(g_t)), g_kind, g_t))  # the queue's (time, kind, seq)
    g_t, g_kind, g_ref = g_t[g_order], g_kind[g_order], g_ref[g_order]
    sends = np.ones(len(g_t), dtype=bool)
    probe_rows = g_kind == _PROBE
    sends[probe_rows] = published[g_ref[probe_rows]]
    # Each sent message is consumed once, at arrival; its queue seq follows its generator's turn.
    c_gen = np.nonzero(sends)[0]
    c_t = g_t[c_gen] + np.where(g_kind[c_gen] == _TARGET, 0, transport_ns)
    # A message that arrives on its generator's nanosecond (a target; any with no transport
    # latency) is the smallest event left when pushed: it is handled right after its generator.
    n_g, now = len(g_t), c_t == g_t[c_gen]
    all_t = np.concatenate([g_t, c_t])
    all_kind = np.concatenate([g_kind, np.where(now, g_kind[c_gen], _CONSUME)])
    all_seq = np.concatenate([np.arange(n_g), np.where(now, c_gen, n_g + c_gen)])
    after = np.concatenate([np.zeros(n_g, dtype=np.int64), now.astype(np.int64)])
    order = np.lexsort((after, all_seq, all_kind, all_t))
    pos = np.empty(len(order), dtype=np.int64)
    pos[order] = np.arange(len(order))
    kk = np.full(n_g, K.CUT, dtype=np.int64)
    kk[g_kind == _COMPASS] = K.COMPASS_SAMPLE
    kk[probe_rows & sends] = K.PROBE_SAMPLE
    kind = np.concatenate([kk[:n_g], np.full(len(c_t), K.CUT)])[order]
    ref = np.concatenate([g_ref, np.zeros(len(c_t), dtype=np.int64)])[order]
    compass_pos = np.empty(nc, dtype=np.int64)
    compass_pos[g_ref[g_kind == _COMPASS]] = pos[:n_g][g_kind == _COMPASS]
    c_pos = pos[n_g:]
    c_order = np.argsort(c_pos)
    return Timeline(
        all_t[order], kind, ref, tc, tp, which, compass_pos,
        c_pos[c_order], g_kind[c_gen][c_order], g_ref[c_gen][c_order],
        tuple(wrap360(h) for _t, h in changes), tt,
    )  # fmt: skip


def _constants(sc: Scenario) -> np.ndarray:
    """The kernel's constants array (``kernel.C_*``) for a scenario."""
    p, sonar = sc.vehicle, sc.sonar
    c = np.zeros(K.N_CONSTANTS)
    c[K.C_MX], c[K.C_MY], c[K.C_MPSI] = p.m_x, p.m_y, p.m_psi
    c[K.C_MXY] = p.m_x - p.m_y
    c[K.C_XU], c[K.C_XUU] = p.linear_damping_surge, p.quadratic_damping_surge
    c[K.C_YV], c[K.C_YVV] = p.linear_damping_sway, p.quadratic_damping_sway
    c[K.C_NR], c[K.C_NRR] = p.linear_damping_yaw, p.quadratic_damping_yaw
    c[K.C_HOLD] = sc.paper_speed_mps if sc.mode == "paper" else np.nan
    c[K.C_YAW_DIST] = sc.yaw_disturbance_nm
    c[K.C_CROSS], c[K.C_ALONG] = sc.current_cross_mps, sc.current_along_mps
    c[K.C_VAR], c[K.C_PERIOD] = sc.current_variation_mps, sc.current_period_s
    c[K.C_STILL] = float(
        sc.current_cross_mps == 0.0 and sc.current_along_mps == 0.0 and sc.current_variation_mps == 0.0
    )
    c[K.C_SEP], c[K.C_LOFF] = sonar.separation_m, sonar.lateral_offset_m
    c[K.C_MINR], c[K.C_MAXR] = sonar.min_range_m, sonar.max_range_m
    c[K.C_SCALE], c[K.C_SNOISE] = sonar.range_scale, sonar.noise_std_m
    c[K.C_CBIAS], c[K.C_CNOISE] = sc.compass.bias_deg, sc.compass.noise_std_deg
    return c


class FastLoop:
    """One run of a scenario supported by ``supports``: build with the scenario, then ``run()``."""

    def __init__(self, sc: Scenario, *, config: ControllerConfig | None = None) -> None:
        self.sc = sc
        self.config = sc.controller_config() if config is None else config
        streams = np.random.SeedSequence(sc.seed).spawn(6)
        rng_sonar, rng_drop, rng_compass, rng_gust, _node, _rec = (np.random.default_rng(s) for s in streams)
        self.transport_ns = int(round(sc.transport_latency_s * _NS))
        self.compute_ns = int(round(sc.compute_latency_s * _NS))
        samples = _samples(sc, int(round(sc.duration_s * _NS)))
        _tc, tp, which = samples
        self.zs = rng_sonar.standard_normal(len(tp))
        self.published = self._published(tp, which, rng_drop.random(len(tp)))
        self.line = timeline(sc, samples, self.published, self.transport_ns)
        self.zc = rng_compass.standard_normal(len(self.line.compass_ns))
        self.step_ns = int(round(sc.internal_step_s * _NS))
        cells = int(self.line.t_ns[-1]) // self.step_ns + 2
        self.gust = self._gusts(sc, rng_gust.standard_normal(cells))

    @staticmethod
    def _gusts(sc: Scenario, z: np.ndarray) -> np.ndarray:
        """The gust of every internal step, from ``_Gusts``'s draws taken at once."""
        a = math.exp(-sc.internal_step_s / sc.gust_time_constant_s) if sc.gust_time_constant_s > 0 else 0.0
        b = sc.gust_std_nm * math.sqrt(1.0 - a * a)
        return K.gust_table(sc.gust_std_nm, a, b, z)

    def _published(self, probe_ns: np.ndarray, probe_of: np.ndarray, drop: np.ndarray) -> np.ndarray:
        """``SonarModel.publishes`` of every probe sample (the dropout draws taken in sample order)."""
        sonar = self.sc.sonar
        pub = ~(drop < sonar.dropout_probability)
        names = np.array(PROBES)[probe_of]
        if sonar.dead_probe:
            pub &= names != sonar.dead_probe
        if sonar.burst_start_s is not None:
            t_s = probe_ns / _NS
            inside = t_s >= sonar.burst_start_s
            if sonar.burst_end_s is not None:
                inside &= t_s < sonar.burst_end_s
            if sonar.burst_probes:
                inside &= np.isin(names, list(sonar.burst_probes))
            pub &= ~inside
        return pub

    def _geometry(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Segments (start, direction, length, station), their axis unit vectors, and the walls."""
        tunnel = self.sc.tunnel()
        segs = np.array([(s[0][0], s[0][1], s[1][0], s[1][1], s[2], s[3]) for s in tunnel.segments])
        units = np.array([heading_unit(direction_deg(s[1])) for s in tunnel.segments])
        walls = np.array([(a[0], a[1], b[0], b[1]) for a, b in tunnel.walls])
        return segs, units, walls

    def _start(self) -> np.ndarray:
        """The world state array at the start: pose, body velocities, no thrust."""
        sc = self.sc
        x, y = sc.tunnel().point_at(sc.start_station_m, sc.start_offset_m)
        surge = sc.paper_speed_mps if sc.mode == "paper" else sc.initial_surge_mps
        return np.array([x, y, wrap360(sc.initial_heading_deg), surge, 0.0, 0.0, 0.0, 0.0, 0.0])

    def run(self) -> SimColumns:
        """Run to the end; the messages as columns, the node's outputs as it made them."""
        with no_gc():  # the node's outputs: a hundred thousand acyclic objects an hour
            return self._run()

    def _world(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[np.ndarray, ...]]:
        """The kernel's arguments after ``last_j`` and ``step_ns``: constants, state, counters, arrays.

        The arrays are, in ``run_world``'s order: events, pending thrust changes, gusts,
        geometry, compass draws and outputs, probe draws, probes and outputs.
        """
        line = self.line
        segs, units, walls = self._geometry()
        places = np.array([PROBE_PLACES[p] for p in PROBES], dtype=np.float64)
        n_compass = len(line.compass_ns)
        arrays = (
            line.t_ns, line.kind, line.ref,
            np.zeros(n_compass + 1, dtype=np.int64), np.zeros((n_compass + 1, 3)),  # at most one per reading
            self.gust, segs, units, walls,
            self.zc, np.full(n_compass, np.nan), np.full((n_compass, 8), np.nan),
            self.zs, line.probe_of, places, np.full(len(line.probe_ns), np.nan),
        )  # fmt: skip
        return _constants(self.sc), self._start(), np.zeros(4, dtype=np.int64), arrays

    def _limits(self) -> list[int]:
        """Per consumed message, the last event the world may run to before the node reads it.

        The world may run ahead to the next compass message: until the node has read it, no
        thrust change can be due (the node's other outputs do not act on the world).
        """
        line = self.line
        cpos = line.consume_pos[line.consume_kind == _COMPASS]
        nxt = np.searchsorted(cpos, line.consume_pos)
        ahead = cpos[np.minimum(nxt, len(cpos) - 1)] if len(cpos) else np.zeros_like(nxt)
        out: list[int] = np.where(nxt < len(cpos), ahead, len(line.t_ns) - 1).tolist()
        return out

    def _run(self) -> SimColumns:
        sc, line = self.sc, self.line
        c, fs, ist, world = self._world()
        pend_t, pend_w, compass_out, truth, probe_out = world[3], world[4], world[10], world[11], world[15]
        run_world, step_ns, limit = K.run_world, self.step_ns, self._limits()
        ctl = HeadingController(self.config)
        on_range, on_heading, on_target = ctl.on_range, ctl.on_heading, ctl.on_target
        wrench_of = WrenchOf(self.config.allocator)
        maker = RangeMaker(sc.sonar.min_range_m, sc.sonar.max_range_m, sc.sonar.field_of_view_rad)
        lo, hi = maker.lo, maker.hi
        t0, tc, tp = sc.start_time_ns, line.compass_ns.tolist(), line.probe_ns.tolist()
        names = [PROBES[i] for i in line.probe_of.tolist()]
        pos_t, kinds, refs = line.t_ns[line.consume_pos].tolist(), line.consume_kind.tolist(), line.consume_ref.tolist()
        plans: list[HeadingPlan] = []
        controls: list[YawControl] = []
        commands: list[ThrusterCommand] = []
        plan_at: list[int] = []
        control_at: list[int] = []
        done, tail, compute = -1, 0, self.compute_ns
        for i in range(len(kinds)):
            if limit[i] > done:
                done = limit[i]
                run_world(c, fs, ist, done, step_ns, *world)
            kind, k = kinds[i], refs[i]
            if kind == _PROBE:
                plan = on_range(t0 + tp[k], names[k], probe_out.item(k), lo, hi)
                if plan is not None:
                    plans.append(plan)
                    plan_at.append(i)
            elif kind == _COMPASS:
                result = on_heading(t0 + tc[k], compass_out.item(k))
                if result is not None:
                    controls.append(result[0])
                    commands.append(result[1])
                    control_at.append(i)
                    pend_t[tail] = pos_t[i] + compute
                    pend_w[tail] = wrench_of(result[1].thrust_n)
                    tail += 1
                    ist[3] = tail
            else:
                on_target(t0 + int(line.target_ns[k]), line.targets[k])
        return SimColumns(
            sc, self.config, run_config_json(sc, self.config), line, self.transport_ns, self.compute_ns,
            compass_out, truth, probe_out, (lo, hi), plans, np.array(plan_at, dtype=np.int64), controls, commands,
            np.array(control_at, dtype=np.int64),
        )  # fmt: skip
