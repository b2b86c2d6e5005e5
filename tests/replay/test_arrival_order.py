"""Replay follows the order the node consumed its inputs, not their stamps (issue 22).

On the vehicle every topic has its own callback thread, so at the edge of a probe
silence the node can take a later probe's reading before an earlier one's: here
stern_left (2.0875 s) before bow_left (2.0625 s) as three silent probes come back.
bow_left's last reading is then older than max_age_s by stamp, so stern_left's
reading completes the frame without it (ONE_SIDE, from the right wall), where stamp
order completes it with it (OK). The same holds for a latched target the node takes
after its first compass reading. These logs are made without ROS: the events go
through a ``HeadingController`` in the node's order, and the recorder stores them in
stamp order, as ``rosbag record`` does when its log times run with the stamps.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import pytest

from uuvlab.logs import open_log
from uuvlab.logs.contract import ConfigText, HeadingReading, RangeReading, Record
from uuvlab.logs.writers import write_log
from uuvlab.onboard import PROBES, ControllerConfig, HeadingController, __version__
from uuvlab.onboard.topics import (
    COMPASS_TOPIC,
    CONFIG_TOPIC,
    CONTROL_TOPIC,
    PLAN_TOPIC,
    SONAR_TOPICS,
    TARGET_TOPIC,
    THRUSTER_TOPIC,
)
from uuvlab.replay import DIVERGED, IDENTICAL, replay

T0 = 1_700_000_000_000_000_000
MS = 1_000_000
SILENT = ("bow_right", "stern_right", "bow_left")  # silent over [1 s, 2 s); stern_left goes on


def _inputs(duration_ms: int) -> list[tuple[int, str, object]]:
    """(stamp, topic, message) of every sensor message, in stamp order."""
    out: list[tuple[int, str, object]] = []
    for t in range(0, duration_ms + 1, 50):
        heading = 10.0 + 2.0 * math.sin(t / 700.0)
        out.append((t * MS, COMPASS_TOPIC, HeadingReading(T0 + t * MS, heading)))
    for frame in range(0, duration_ms, 100):
        for i, probe in enumerate(PROBES):
            t_ns = frame * MS + (25 * i + 12) * MS + MS // 2
            if probe in SILENT and 1000 * MS <= t_ns < 2000 * MS:
                continue
            wall = 1.4 + 0.2 * i + 0.1 * math.sin(t_ns / 3e8) if i < 2 else 1.9 - 0.1 * math.cos(t_ns / 4e8)
            out.append((t_ns, SONAR_TOPICS[probe], RangeReading(T0 + t_ns, probe, wall, 0.2, 10.0, 0.1)))
    out.sort(key=lambda e: e[0])
    return out


def _node_order(inputs: list[tuple[int, str, object]], late_target: bool) -> list[tuple[int, str, object]]:
    """The order a loaded node took them in: bow_left's first reading after the silence
    after stern_left's, and (``late_target``) the latched target after the first compass reading."""
    order = list(inputs)
    bl = next(k for k, (t, topic, _m) in enumerate(order) if topic == SONAR_TOPICS["bow_left"] and t >= 2000 * MS)
    sl = next(k for k, (t, topic, _m) in enumerate(order) if topic == SONAR_TOPICS["stern_left"] and t > order[bl][0])
    order.insert(sl, order.pop(bl))  # bow_left now right after stern_left
    target = (0, TARGET_TOPIC, HeadingReading(T0, 12.0))
    order.insert(1 if late_target else 0, target)
    return order


def _write(tmp_path: Path, late_target: bool, links: bool) -> Path:
    """The log of a node that consumed the inputs in ``_node_order``; outputs without the new
    links (``links=False``) as a log recorded before they existed would have them."""
    inputs = _inputs(3000)
    cfg = ControllerConfig()
    ctl = HeadingController(cfg)
    doc = {"software_version": __version__, "controller": cfg.to_dict()}
    records = [Record(CONFIG_TOPIC, T0, ConfigText(json.dumps(doc, sort_keys=True)))]
    records += [Record(TARGET_TOPIC, T0, HeadingReading(T0, 12.0))]
    records += [Record(topic, msg.stamp_ns + 2 * MS, msg) for _t, topic, msg in inputs]  # type: ignore[attr-defined]
    for _t, topic, msg in _node_order(inputs, late_target):
        if topic == TARGET_TOPIC:
            ctl.on_target(msg.stamp_ns, msg.heading_deg)  # type: ignore[attr-defined]
        elif topic == COMPASS_TOPIC:
            out = ctl.on_heading(msg.stamp_ns, msg.heading_deg)  # type: ignore[attr-defined]
            assert out is not None
            control, cmd = out
            if not links:
                control = dataclasses.replace(control, target_stamp_ns=0)
            records += [
                Record(CONTROL_TOPIC, control.stamp_ns + 3 * MS, control),
                Record(THRUSTER_TOPIC, control.stamp_ns + 3 * MS, cmd),
            ]
        else:
            plan = ctl.on_range(msg.stamp_ns, msg.probe, msg.range_m, msg.min_range_m, msg.max_range_m)  # type: ignore[attr-defined]
            if plan is not None:
                if not links:
                    plan = dataclasses.replace(plan, target_stamp_ns=0, range_order="")
                records.append(Record(PLAN_TOPIC, plan.stamp_ns + 3 * MS, plan))
    records.sort(key=lambda r: r.log_time_ns)
    return write_log(records, tmp_path / f"order-{late_target}-{links}.bag", "ros1")


def _plan_at(log: Any, t_ms: float) -> Any:
    t = (log.plan["stamp_ns"] - T0) / 1e6
    return log.plan[(t - t_ms).abs() < 1e-6].iloc[0]


def test_a_frame_completed_out_of_stamp_order_replays_identical(tmp_path: Path) -> None:
    log = open_log(_write(tmp_path, late_target=True, links=True), cache=False)
    edge = _plan_at(log, 2087.5)
    assert edge["status"] == "ONE_SIDE"  # bow_left's 2.0625 s reading came after this frame
    assert edge["range_order"] == "013" and edge["bow_left_stamp_ns"] - T0 == 962_500_000
    assert _plan_at(log, 2187.5)["range_order"] == "20123"  # it, then the next frame's readings
    assert log.control["target_stamp_ns"].iloc[0] == 0  # the first command came before the target
    linked = replay(log)
    assert linked.verdict == IDENTICAL, linked.first_divergence
    assert replay(log, order="log").verdict == DIVERGED  # the stamps alone do not say it


def test_without_the_order_links_the_frames_cut_still_places_the_edge(tmp_path: Path) -> None:
    # A log from before range_order: the plan's four range stamps say which readings its frame
    # held, and within a frame stamp order completes it no earlier than the node did here.
    log = open_log(_write(tmp_path, late_target=False, links=False), cache=False)
    assert set(log.plan["range_order"]) == {""}
    assert set(log.plan["target_stamp_ns"]) == {0}
    assert replay(log).verdict == IDENTICAL


@pytest.mark.parametrize("late_target", [False, True])
def test_target_links_place_a_late_target(tmp_path: Path, late_target: bool) -> None:
    log = open_log(_write(tmp_path, late_target=late_target, links=True), cache=False)
    assert replay(log).verdict == IDENTICAL


def test_log_order_differences_count_a_frame_at_its_last_reading_in_the_file(tmp_path: Path) -> None:
    # The node took stern_left (87.5 ms) before bow_left (62.5 ms), so bow_left completed the
    # frame, and then the 75 ms compass reading. The file is in stamp order: bow_left, the
    # 75 ms reading, stern_left. Log order completes the frame only at stern_left, after that
    # reading, so log order would place it differently: 1 of 3 (worked out by hand).
    ms = {p: (25 * i + 12) * MS + MS // 2 for i, p in enumerate(PROBES)}
    reading = {p: RangeReading(T0 + t, p, 1.5, 0.2, 10.0, 0.1) for p, t in ms.items()}
    node: list[tuple[str, object]] = [
        (TARGET_TOPIC, HeadingReading(T0, 12.0)),
        (COMPASS_TOPIC, HeadingReading(T0, 10.0)),
    ]
    node += [(SONAR_TOPICS[p], reading[p]) for p in ("bow_right", "stern_right", "stern_left", "bow_left")]
    node += [(COMPASS_TOPIC, HeadingReading(T0 + 75 * MS, 10.5)), (COMPASS_TOPIC, HeadingReading(T0 + 125 * MS, 11.0))]
    cfg = ControllerConfig()
    ctl = HeadingController(cfg)
    doc = {"software_version": __version__, "controller": cfg.to_dict()}
    records = [Record(CONFIG_TOPIC, T0, ConfigText(json.dumps(doc, sort_keys=True)))]
    for topic, msg in node:
        records.append(Record(topic, msg.stamp_ns + 2 * MS, msg))  # type: ignore[attr-defined]
        if topic == TARGET_TOPIC:
            ctl.on_target(msg.stamp_ns, msg.heading_deg)  # type: ignore[attr-defined]
        elif topic == COMPASS_TOPIC:
            out = ctl.on_heading(msg.stamp_ns, msg.heading_deg)  # type: ignore[attr-defined]
            assert out is not None
            records += [
                Record(CONTROL_TOPIC, out[0].stamp_ns + 3 * MS, out[0]),
                Record(THRUSTER_TOPIC, out[0].stamp_ns + 3 * MS, out[1]),
            ]
        else:
            plan = ctl.on_range(msg.stamp_ns, msg.probe, msg.range_m, msg.min_range_m, msg.max_range_m)  # type: ignore[attr-defined]
            if plan is not None:
                records.append(Record(PLAN_TOPIC, plan.stamp_ns + 3 * MS, plan))
    records.sort(key=lambda r: r.log_time_ns)
    log = open_log(write_log(records, tmp_path / "edge.bag", "ros1"), cache=False)
    assert log.plan["range_order"].tolist() == ["0132"]
    assert log.control["plan_stamp_ns"].tolist() == [0, T0 + ms["stern_left"], T0 + ms["stern_left"]]
    linked = replay(log)
    assert linked.verdict == IDENTICAL, linked.first_divergence
    assert linked.order_differences == 1
    assert replay(log, order="log").verdict == DIVERGED
