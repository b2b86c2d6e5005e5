"""Why a signal of a MissionLog is empty, in words a user can act on (issue 23).

A verb that needs a signal the log did not give (``score`` the heading,
``replay`` the ranges) says why from what the reading found: the log holds no
messages at all; no topic of the log could carry it; the topic the map names
(the user's map, or the guess) is not in the log, or holds no messages, or its
messages gave nothing. Each answer names the topic read, once, and the next
step. The log's file is not named here: the error that carries the answer
names it. ``coverage_note`` says when signals fill only part of the log's time.
"""

from __future__ import annotations

from dataclasses import dataclass

from .guess import HOW
from .issues import NO_MESSAGES
from .model import MissionLog
from .topicmap import default_map

#: what a signal is called in a message
SIGNAL_WORDS = {
    "heading": "compass heading",
    "target": "target heading",
    "ranges": "sonar ranges",
    "thrusters": "thruster commands",
    "ground_truth": "ground truth",
    "plan": "plans",
    "control": "yaw controls",
}


__all__ = [
    "NO_MESSAGES",
    "SIGNAL_WORDS",
    "Coverage",
    "coverage",
    "coverage_note",
    "empty_reason",
    "is_empty_log",
    "next_step",
    "why_empty",
]


def is_empty_log(log: MissionLog) -> bool:
    """Whether the log holds no message at all (then nothing else about it needs saying)."""
    return log.meta.message_count == 0


def why_empty(log: MissionLog, signal: str) -> str:
    """One line: why ``log``'s ``signal`` table has no rows, with the topic read and the next step.

    ``no compass heading: /vehicle/compass (the topic map's [heading]) is not in
    the log; map the heading in the Logs page's map editor or ...``; a log with
    no message at all: ``the log holds no messages`` (nothing to map).
    """
    if is_empty_log(log):
        return NO_MESSAGES
    return f"{empty_reason(log, signal)}; {next_step(signal)}"


def next_step(*signals: str) -> str:
    """What to do about signals a log did not give: map them (the editor, a file, ``--suggest-map``)."""
    names = " and the ".join(s.replace("_", " ") for s in signals)
    return HOW.replace("map it", f"map the {names}", 1)


def empty_reason(log: MissionLog, signal: str) -> str:
    """Why ``signal`` has no rows, naming the topic read (the user's map, the contract or the guess); no next step."""
    what = SIGNAL_WORDS.get(signal, signal)
    if is_empty_log(log):
        return NO_MESSAGES
    sources = log.signal_map.for_signal(signal)
    if not sources:
        told = next((m for m in log.signal_map.missing if m.startswith(signal + ":")), None)
        if told is None:  # only a user's map leaves a signal out without the guesser's word on it
            return f"no {what}: the topic map has no [{signal}] table"
        near = told.split(" (topics that could carry it: ", 1)
        could = f" (topics that could carry it: {near[1].split(')')[0]})" if len(near) == 2 else ""
        return f"no {what}: no topic of the log fits{could}"
    counts = {t.name: t.count for t in log.meta.topics}
    topics = tuple(dict.fromkeys(s.topic for s in sources))
    named, origin = ", ".join(topics), _origin(log, signal)
    absent = [t for t in topics if t not in counts]
    if absent:
        return f"no {what}: {', '.join(absent)} ({origin}) {'is' if len(absent) == 1 else 'are'} not in the log"
    if all(counts[t] == 0 for t in topics):
        return f"no {what}: {named} ({origin}) holds no messages"
    found = next((i.message for i in log.issues if i.topic in topics), "")
    because = f" ({found})" if found else ""
    return f"no {what}: the messages of {named} ({origin}) gave none{because}: check the field and converter"


def _origin(log: MissionLog, signal: str) -> str:
    """Who named the topics of ``signal``: the guesser, the vehicle contract, or the user's topic map."""
    if any(g.startswith(signal) for g in log.signal_map.guessed):
        return "guessed"
    if log.signal_map.for_signal(signal) == default_map().for_signal(signal):
        return "the vehicle contract's"
    return f"the topic map's [{signal}]"


@dataclass(frozen=True)
class Coverage:
    """The span of the log's time one signal's rows fill: from ``start_s`` to ``end_s``, ``share`` of the log."""

    signal: str
    start_s: float
    end_s: float
    share: float


#: a signal filling less of the log's time than this is said to cover part of it
PARTIAL_SHARE = 0.9
#: the signals sampled over time (not the target: one latched message holds until the next)
TIMED_SIGNALS = ("heading", "ranges", "thrusters", "plan", "control", "ground_truth")


def coverage(log: MissionLog) -> tuple[Coverage, ...]:
    """Per signal with rows, the span of the log's time it fills (the log's duration from 0 to ``duration_s``)."""
    total = log.meta.duration_s
    out = []
    for name in TIMED_SIGNALS:
        t = log.tables[name]["t_s"]
        if len(t) and total > 0:
            lo, hi = float(t.min()), float(t.max())
            out.append(Coverage(name, lo, hi, (hi - lo) / total))
    return tuple(out)


def coverage_note(log: MissionLog, least_share: float = PARTIAL_SHARE) -> str | None:
    """One line naming the signals that fill only part of the log's time, and where; None when all fill it.

    ``heading, target, thrusters cover 0.1-23.7 s of the log's 135.6 s (17 %): the rest of
    the log holds other messages only``, so a plot whose data sits in a corner of its
    time axis says why.
    """
    part = [c for c in coverage(log) if c.share < least_share]
    if not part:
        return None
    spans: dict[tuple[float, float], list[str]] = {}
    for c in part:
        spans.setdefault((round(c.start_s, 1), round(c.end_s, 1)), []).append(SIGNAL_WORDS.get(c.signal, c.signal))
    total = log.meta.duration_s
    said = [
        f"{', '.join(names)} {'cover' if len(names) > 1 else 'covers'} {lo:.1f}-{hi:.1f} s of the log's "
        f"{total:.1f} s ({100 * (hi - lo) / total:.0f} %)"
        for (lo, hi), names in spans.items()
    ]
    return "; ".join(said) + ": the rest of the log's time holds other messages only"
