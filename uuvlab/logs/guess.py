"""``guess_map``: the topic map of a log that does not follow the vehicle contract.

Each signal the contract's topics do not provide (absent, or of a type that
does not fit) is looked for among the log's other topics by type and name
(``candidates``): the heading in an estimator's orientation (nav_msgs/Odometry,
geometry_msgs/PoseStamped / PoseWithCovarianceStamped, sensor_msgs/Imu: ENU
quaternions turned into compass headings) or a Float64 named heading / yaw /
compass; a topic named error / err / residual / diff (an MPC's or a filter's
error, often an Odometry) is never a heading nor a target; ground truth
(``*_gt``, ``ground_truth``) is the ground-truth table, and the heading only
when nothing else carries one (a simulator's pose is not what the vehicle
measured: the guess says so); targets are named reference / setpoint / target /
desired / cmd; ranges are sensor_msgs/Range or single-beam LaserScans named
like the probes; thruster commands are per-thruster float topics or one array.
A scanning sonar's head angle (``/tritech_micron/heading``) is not a heading.
Where several topics fit, the best is taken, and the guess says so and lists
the others; a signal nothing fits is listed as missing with how to map it.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

from .topicmap import FIXED, SIGNALS, VALUE_SIGNALS, SignalSource, TopicMap, default_map

_PROBE_WORDS = {
    "bow_right": (("bow", "front", "fore", "fwd"), ("right", "starboard", "stbd")),
    "stern_right": (("stern", "rear", "aft", "back"), ("right", "starboard", "stbd")),
    "bow_left": (("bow", "front", "fore", "fwd"), ("left", "port")),
    "stern_left": (("stern", "rear", "aft", "back"), ("left", "port")),
}
_SHORT = {"bow_right": ("fr", "br"), "stern_right": ("rr", "sr"), "bow_left": ("fl", "bl"), "stern_left": ("rl", "sl")}
_GT = ("gt", "groundtruth", "truth")
_TARGET = ("reference", "ref", "setpoint", "target", "desired", "cmd", "goal", "command")
_SONAR = ("sonar", "micron", "tritech", "ping", "scan", "sss", "mbes", "echosounder", "pan", "tilt")
_ESTIMATE = ("filtered", "ekf", "ukf", "estimate", "estimated", "est", "nav", "odom", "odometry", "state", "fused")
_HEADING = ("heading", "compass", "yaw")
#: names of errors and residuals: an orientation under such a name is a difference, never a heading
_ERROR = ("error", "errors", "err", "residual", "residuals", "diff", "innovation")
_THRUST = ("thruster", "thrusters", "thrust", "motor", "motors", "prop")
#: orientation-carrying types: the field of the quaternion, and of the whole Pose (for ground truth)
_ORIENTED = {
    "nav_msgs/Odometry": ("pose.pose.orientation", "pose.pose"),
    "geometry_msgs/PoseWithCovarianceStamped": ("pose.pose.orientation", "pose.pose"),
    "geometry_msgs/PoseStamped": ("pose.orientation", "pose"),
    "sensor_msgs/Imu": ("orientation", ""),
}
_FLOATS = ("std_msgs/Float64", "std_msgs/Float32")
#: how to fill a missing signal, said once in every missing-signal message
HOW = "map it in the Logs page's map editor or a --topic-map file (uuvlab inspect --suggest-map LOG writes one)"


@dataclass(frozen=True)
class Candidate:
    """A topic that could give a signal: the source it would be, and why it fits."""

    source: SignalSource
    why: str


def _words(topic: str) -> list[str]:
    return [w for w in re.split(r"[^a-z0-9]+", topic.lower()) if w]


def _has(topic: str, keys: tuple[str, ...]) -> bool:
    words = _words(topic)
    joined = "_".join(words)
    return any(k in words for k in keys) or any(len(k) > 4 and k in joined for k in keys)


def is_ground_truth(topic: str) -> bool:
    """Whether a topic's name says it is the simulator's ground truth (``*_gt``, ``ground_truth``)."""
    return _has(topic, _GT) or "ground_truth" in topic.lower()


def is_error(topic: str) -> bool:
    """Whether a topic's name says it is an error or a residual (``/bluerov2/mpc/error``), not a value."""
    return _has(topic, _ERROR)


def _probe_of(topic: str) -> str | None:
    words = _words(topic)
    joined = "_".join(words)
    for probe, (fore_aft, side) in _PROBE_WORDS.items():
        if any(w in joined for w in fore_aft) and any(w in words or w in joined for w in side):
            return probe
    for probe, shorts in _SHORT.items():
        if any(s in words for s in shorts):
            return probe
    return None


def _strip(msgtype: str) -> str:
    return msgtype.replace("/msg/", "/")


def _rank_estimate(topic: str) -> int:
    return 0 if _has(topic, _ESTIMATE) else 1


def _value_candidates(signal: str, types: Mapping[str, str]) -> list[Candidate]:
    """Heading or target candidates, best first."""
    want_target = signal == "target"
    out: list[tuple[tuple[int, int, str], Candidate]] = []
    for t, m in types.items():
        if is_ground_truth(t) or is_error(t) or _has(t, _THRUST) or (_has(t, _TARGET) != want_target):
            continue
        named = _has(t, _HEADING)
        if m == "uuv_msgs/Heading":
            out.append(((0, 0, t), Candidate(SignalSource(signal, t, field="heading_deg"), "uuv_msgs/Heading")))
        elif m in _FLOATS and (named or want_target) and not _has(t, _SONAR):
            rad = "rad" in t.lower()
            src = SignalSource(signal, t, field="data", convert="rad_to_deg" if rad else "none", stamp="log_time")
            why = f"{m} in {'radians' if rad else 'degrees'}, stamped with log time"
            out.append(((1, 0, t), Candidate(src, why)))
        elif m in _ORIENTED and not _has(t, _SONAR):
            rank = list(_ORIENTED).index(m)
            src = SignalSource(signal, t, field=_ORIENTED[m][0], convert="enu_quat_to_heading")
            why = f"{m} orientation, ENU quaternion -> compass heading"
            out.append(((2 + rank, _rank_estimate(t), t), Candidate(src, why)))
        elif m == "sensor_msgs/MagneticField" and not want_target:
            src = SignalSource(signal, t, field="magnetic_field", convert="magnetic_field_to_heading")
            why = "sensor_msgs/MagneticField in a level body frame (x forward, y left), no declination"
            out.append(((9, 0, t), Candidate(src, why)))
    if not want_target:
        out += [((10, 0, c.source.topic), c) for c in _truth_as_heading(types)]
    return [c for _, c in sorted(out, key=lambda kc: kc[0])]


#: said of a heading read from ground truth, wherever the guess is shown
TRUTH_NOTE = "ground truth as the heading: the log holds no measured heading, and the simulator's pose is not a sensor"


def _truth_as_heading(types: Mapping[str, str]) -> list[Candidate]:
    """Ground-truth topics as the heading of last resort (ranked after every measured heading)."""
    out = []
    for t, m in sorted(types.items()):
        if m == _strip(FIXED["ground_truth"]):
            out.append(
                Candidate(SignalSource("heading", t, field="heading_deg"), f"uuv_msgs/GroundTruth; {TRUTH_NOTE}")
            )
        elif m in _ORIENTED and is_ground_truth(t) and not is_error(t):
            src = SignalSource("heading", t, field=_ORIENTED[m][0], convert="enu_quat_to_heading")
            out.append(Candidate(src, f"{m} orientation, ENU quaternion -> compass heading; {TRUTH_NOTE}"))
    return out


def _ground_truth_candidates(types: Mapping[str, str]) -> list[Candidate]:
    out = [
        Candidate(SignalSource("ground_truth", t), "uuv_msgs/GroundTruth")
        for t, m in sorted(types.items())
        if m == _strip(FIXED["ground_truth"])
    ]
    for t, m in sorted(types.items()):
        if m in _ORIENTED and _ORIENTED[m][1] and is_ground_truth(t):
            src = SignalSource("ground_truth", t, field=_ORIENTED[m][1])
            out.append(Candidate(src, f"{m} named as ground truth: position and ENU heading"))
    return out


def _index_of(topic: str) -> int | None:
    digits = [w for w in _words(topic) if w.isdigit()]
    if digits:
        return int(digits[-1])
    m = re.search(r"(\d+)$", _words(topic)[-1]) if _words(topic) else None
    return int(m.group(1)) if m else None


def _thruster_candidates(types: Mapping[str, str]) -> list[list[Candidate]]:
    """Sets of thruster sources, best first: a uuv_msgs command, per-thruster float topics, an array."""
    sets = [
        [Candidate(SignalSource("thrusters", t), "uuv_msgs/ThrusterCommand")]
        for t, m in sorted(types.items())
        if m == _strip(FIXED["thrusters"])
    ]
    per: dict[int, str] = {}
    for t, m in types.items():
        scalar = m in _FLOATS or m.endswith("/FloatStamped")
        idx = _index_of(t) if scalar and _has(t, _THRUST) else None
        if idx is not None:
            per.setdefault(idx, t)
    if len(per) >= 4:
        chosen = sorted(per.items())[:4]
        sets.append(
            [
                Candidate(
                    SignalSource(
                        "thrusters",
                        t,
                        field="data",
                        thruster=k + 1,
                        stamp=_float_stamp(types[t]),
                        unit=unit_of_type(types[t]),
                    ),
                    f"{types[t]}, one topic per thruster"
                    + (f", {unit_of_type(types[t])} inputs" if unit_of_type(types[t]) else ""),
                )
                for k, (_, t) in enumerate(chosen)
            ]
        )
    for t, m in sorted(types.items()):
        if m in ("std_msgs/Float32MultiArray", "std_msgs/Float64MultiArray") and _has(t, _THRUST):
            sets.append([Candidate(SignalSource("thrusters", t, field="data", stamp="log_time"), f"{m}, data[0..3]")])
    return sets


def unit_of_type(msgtype: str) -> str:
    """The unit a thruster topic's type says its values are in ("": the type does not say)."""
    # the uuv_simulator / Gazebo thruster plugin takes normalised inputs (issue 23), never newtons
    return "normalised" if _strip(msgtype).startswith("uuv_gazebo_ros_plugins_msgs/") else ""


def _float_stamp(msgtype: str) -> str:
    return "log_time" if msgtype in _FLOATS else "header"


def _range_candidates(probe: str, types: Mapping[str, str]) -> list[Candidate]:
    out = []
    for t, m in sorted(types.items()):
        if _probe_of(t) != probe:
            continue
        if m == "sensor_msgs/Range":
            src = SignalSource("ranges", t, field="range", probe=probe, min_field="min_range", max_field="max_range")
            out.append(Candidate(src, "sensor_msgs/Range, name matches"))
        elif m == "sensor_msgs/LaserScan":
            src = SignalSource(
                "ranges", t, field="ranges[0]", probe=probe, min_field="range_min", max_field="range_max"
            )
            out.append(Candidate(src, "sensor_msgs/LaserScan, first beam, name matches"))
    return out


def candidates(topics: Mapping[str, str]) -> dict[str, list[list[Candidate]]]:
    """Per signal (per probe for ranges: ``ranges:<probe>``), the sets of sources that could give it, best first."""
    types = {t: _strip(m) for t, m in topics.items() if isinstance(t, str) and isinstance(m, str)}
    out: dict[str, list[list[Candidate]]] = {}
    for probe in _PROBE_WORDS:
        out[f"ranges:{probe}"] = [[c] for c in _range_candidates(probe, types)]
    for signal in VALUE_SIGNALS:
        out[signal] = [[c] for c in _value_candidates(signal, types)]
    for signal, typ in FIXED.items():
        if signal == "thrusters":
            out[signal] = _thruster_candidates(types)
        elif signal == "ground_truth":
            out[signal] = [[c] for c in _ground_truth_candidates(types)]
        else:
            cands = sorted(t for t, m in types.items() if m == _strip(typ))
            if signal == "config":
                cands = [t for t in cands if "config" in t.lower()]
            out[signal] = [[Candidate(SignalSource(signal, t), f"type {_strip(typ)}")] for t in cands]
    return out


def guess_map(topics: Mapping[str, str], base: TopicMap | None = None) -> TopicMap:
    """The map to use for a log with ``topics`` (name -> type, ROS 2 style or ROS 1).

    Starts from ``base`` (default: the contract); every signal whose topic is
    absent from the log (or of the wrong type) is guessed from types and names.
    Returns the map with the guesses (and the other candidates) and the
    still-missing signals listed.
    """
    types = {t: _strip(m) for t, m in topics.items() if isinstance(t, str) and isinstance(m, str)}
    kept: list[SignalSource] = []
    guessed: list[str] = []
    missing: list[str] = []
    need: list[str] = []
    for s in (base or default_map()).sources:
        key = f"ranges:{s.probe}" if s.signal == "ranges" else s.signal
        if s.topic in types and _type_fits(s, types[s.topic]):
            kept.append(s)
        else:
            if s.topic in types:
                guessed.append(f"{s.signal}: {s.topic} has type {types[s.topic]}, not usable as is")
            if key not in need:
                need.append(key)
    used = {s.topic for s in kept}
    cands = candidates(topics)
    for key in need:
        # ground truth may share its topic with the heading it stands in for (nothing else reads it)
        sets = [cs for cs in cands.get(key, []) if key == "ground_truth" or not any(c.source.topic in used for c in cs)]
        name = key.replace(":", " ")
        if not sets:
            missing.append(_missing(key, types) if key in _TOLD else name)
            continue
        best = sets[0]
        kept += [c.source for c in best]
        used |= {c.source.topic for c in best}
        shown = best[0].source.topic if len(best) == 1 else ", ".join(c.source.topic for c in best)
        others = [cs[0].source.topic for cs in sets[1:]]
        more = f"; other candidates: {', '.join(others)}" if others else ""
        guessed.append(f"{name}: {shown} ({best[0].why}){more}{_passed_over(key, types)}")
    order = {s: i for i, s in enumerate(SIGNALS)}
    kept.sort(key=lambda s: order[s.signal])
    return TopicMap(tuple(kept), tuple(guessed), tuple(missing))


#: the signals whose absence a user of a foreign log can do something about (not the recorded outputs)
_TOLD = ("heading", "target")


def _missing(signal: str, types: Mapping[str, str]) -> str:
    """A missing heading or target: how to map it, and the topics a map could name (of a type that can carry it)."""
    near = sorted(t for t, m in types.items() if _could_carry(m))
    shown = ", ".join(near[:8]) + (", ..." if len(near) > 8 else "")
    told = f" (topics that could carry it: {shown})" if near else ""
    return f"{signal}: no topic fits{told}{_passed_over(signal, types)}; {HOW}"


def _could_carry(msgtype: str) -> bool:
    """A type a heading or a target can be read from (an orientation, a float, a uuv_msgs/Heading)."""
    return msgtype in _ORIENTED or msgtype in _FLOATS or msgtype == "uuv_msgs/Heading"


def _passed_over(key: str, types: Mapping[str, str]) -> str:
    """For a heading or target: the topics of a fitting type left out because their names say error."""
    if key not in _TOLD:
        return ""
    errors = sorted(t for t, m in types.items() if _could_carry(m) and is_error(t))
    return f"; not taken: {', '.join(errors)} (named as an error or residual, not a {key})" if errors else ""


def _type_fits(s: SignalSource, msgtype: str) -> bool:
    if s.signal in FIXED and not s.foreign:
        return msgtype == _strip(FIXED[s.signal])
    return True  # value signals: the field path is checked when decoding
