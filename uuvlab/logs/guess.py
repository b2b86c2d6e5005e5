"""``guess_map``: the topic map of a log that does not follow the vehicle contract.

Each signal the contract's topics do not provide (absent, or of a type
that does not fit) is looked for among the log's other topics by type and
name: a ``sensor_msgs/Range`` whose name says which probe, a heading-like
value (uuv_msgs/Heading, Float64, IMU / odometry / pose orientation,
magnetic field), the uuv_msgs types by type alone. A signal is taken only
when exactly one topic fits; every guess and every gap is listed.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from .topicmap import FIXED, SIGNALS, VALUE_SIGNALS, SignalSource, TopicMap, default_map

_PROBE_WORDS = {
    "bow_right": (("bow", "front", "fore", "fwd"), ("right", "starboard", "stbd")),
    "stern_right": (("stern", "rear", "aft", "back"), ("right", "starboard", "stbd")),
    "bow_left": (("bow", "front", "fore", "fwd"), ("left", "port")),
    "stern_left": (("stern", "rear", "aft", "back"), ("left", "port")),
}
_SHORT = {"bow_right": ("fr", "br"), "stern_right": ("rr", "sr"), "bow_left": ("fl", "bl"), "stern_left": ("rl", "sl")}
#: heading-like messages whose orientation quaternion gives the compass heading: type, field, stamp
_ORIENTED = (
    ("sensor_msgs/Imu", "orientation", "header"),
    ("nav_msgs/Odometry", "pose.pose.orientation", "header"),
    ("geometry_msgs/PoseStamped", "pose.orientation", "header"),
)

#: (topic, ROS 1 style type) -> whether a topic qualifies
Predicate = Callable[[str, str], bool]


def _words(topic: str) -> list[str]:
    out, cur = [], ""
    for ch in topic.lower():
        if ch.isalnum():
            cur += ch
        else:
            if cur:
                out.append(cur)
            cur = ""
    return out + ([cur] if cur else [])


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


def guess_map(topics: Mapping[str, str], base: TopicMap | None = None) -> TopicMap:
    """The map to use for a log with ``topics`` (name -> type, ROS 2 style or ROS 1).

    Starts from ``base`` (default: the contract); every signal whose topic is
    absent from the log (or of the wrong type) is guessed from types and names.
    Returns the map with the guesses and the still-missing signals listed.
    """
    g = _Guess(topics)
    need = g.keep_fitting(base or default_map())
    if "ranges" in need:
        g.ranges(need["ranges"])
    for signal in VALUE_SIGNALS:
        if signal in need:
            g.value(signal)
    for signal, typ in FIXED.items():
        if signal in need:
            g.fixed(signal, typ)
    return g.result()


class _Guess:
    """A map being guessed: the sources kept, the topics they use, what was guessed and what is missing."""

    def __init__(self, topics: Mapping[str, str]) -> None:
        # a damaged log may hand over a topic without name or type (None): it can fit no signal
        self.types = {t: _strip(m) for t, m in topics.items() if isinstance(t, str) and isinstance(m, str)}
        self.kept: list[SignalSource] = []
        self.used: set[str] = set()
        self.guessed: list[str] = []
        self.missing: list[str] = []

    def keep_fitting(self, base: TopicMap) -> dict[str, list[SignalSource]]:
        """Keep the base's sources the log provides; the others, by signal, are to be guessed."""
        need: dict[str, list[SignalSource]] = {}
        for s in base.sources:
            if s.topic in self.types and _type_fits(s, self.types[s.topic]):
                self.kept.append(s)
            else:
                if s.topic in self.types:
                    self.guessed.append(f"{s.signal}: {s.topic} has type {self.types[s.topic]}, not usable as is")
                need.setdefault(s.signal, []).append(s)
        self.used = {s.topic for s in self.kept}
        return need

    def free(self, pred: Predicate) -> list[str]:
        """The topics no kept source uses that ``pred`` accepts, sorted."""
        return sorted(t for t, m in self.types.items() if t not in self.used and pred(t, m))

    def _take(self, src: SignalSource, why: str) -> None:
        self.kept.append(src)
        self.used.add(src.topic)
        self.guessed.append(why)

    def ranges(self, wanted: list[SignalSource]) -> None:
        """Per missing probe, the one free sensor_msgs/Range topic whose name names that probe."""
        have = {s.probe for s in self.kept if s.signal == "ranges"} | {p for s in self.kept for p in s.probes}
        for s in wanted:
            if s.probe in have:
                continue
            cands = [t for t in self.free(lambda t, m: m == "sensor_msgs/Range") if _probe_of(t) == s.probe]
            if len(cands) == 1:
                src = SignalSource(
                    "ranges", cands[0], field="range", probe=s.probe, min_field="min_range", max_field="max_range"
                )
                self._take(src, f"ranges {s.probe}: {cands[0]} (sensor_msgs/Range, name matches)")
            else:
                self.missing.append(f"ranges {s.probe}" + (f" (candidates: {', '.join(cands)})" if cands else ""))

    def value(self, signal: str) -> None:
        """A heading or target source from types and names."""
        found = _guess_value(signal, self.free)
        if found:
            self._take(found[0], f"{signal}: {found[0].topic} ({found[1]})")
        else:
            self.missing.append(signal)

    def fixed(self, signal: str, typ: str) -> None:
        """A uuv_msgs (or config) signal: the one free topic of its type (config: named so)."""
        wanted = _strip(typ)
        cands = self.free(lambda t, m: m == wanted)
        if signal == "config":
            cands = [t for t in cands if "config" in t.lower()]
        if len(cands) == 1:
            self._take(SignalSource(signal, cands[0]), f"{signal}: {cands[0]} (type {wanted})")
        else:
            self.missing.append(signal + (f" (candidates: {', '.join(cands)})" if cands else ""))

    def result(self) -> TopicMap:
        """The guessed map, its sources in signal order."""
        order = {s: i for i, s in enumerate(SIGNALS)}
        kept = sorted(self.kept, key=lambda s: order[s.signal])
        return TopicMap(tuple(kept), tuple(self.guessed), tuple(self.missing))


def _type_fits(s: SignalSource, msgtype: str) -> bool:
    if s.signal in FIXED:
        return msgtype == _strip(FIXED[s.signal])
    return True  # value signals: the field path is checked when decoding


def _named(topic: str, is_target: bool) -> bool:
    """Whether a topic's name says it is a target heading (``is_target``) or a measured one."""
    w = topic.lower()
    has_target = any(k in w for k in ("target", "setpoint", "desired", "goal"))
    if is_target:
        return has_target
    return not has_target and any(k in w for k in ("heading", "compass", "yaw"))


def _of_type(typ: str) -> Predicate:
    return lambda t, m: m == typ


def _named_of_type(typ: str, is_target: bool) -> Predicate:
    return lambda t, m: m == typ and _named(t, is_target)


def _guess_value(signal: str, free: Callable[[Predicate], list[str]]) -> tuple[SignalSource, str] | None:
    """A heading or target source from types and names, with what was assumed."""
    is_target = signal == "target"
    c = free(lambda t, m: m == "uuv_msgs/Heading" and _named(t, is_target))
    if len(c) == 1:
        return SignalSource(signal, c[0], field="heading_deg"), "uuv_msgs/Heading"
    for typ in ("std_msgs/Float64", "std_msgs/Float32"):
        c = free(_named_of_type(typ, is_target))
        if len(c) == 1:
            rad = "rad" in c[0].lower()
            conv = "rad_to_deg" if rad else "none"
            return (
                SignalSource(signal, c[0], field="data", convert=conv, stamp="log_time"),
                f"{typ} in {'radians' if rad else 'degrees'}, stamped with log time",
            )
    if is_target:
        return None
    for typ, fld, stamp in _ORIENTED:
        c = free(_of_type(typ))
        if len(c) == 1:
            return (
                SignalSource(signal, c[0], field=fld, convert="enu_quat_to_heading", stamp=stamp),
                f"{typ} orientation, ENU quaternion -> compass heading",
            )
    c = free(lambda t, m: m == "sensor_msgs/MagneticField")
    if len(c) == 1:
        return (
            SignalSource(signal, c[0], field="magnetic_field", convert="magnetic_field_to_heading"),
            "sensor_msgs/MagneticField in a level body frame (x forward, y left), no declination",
        )
    return None
