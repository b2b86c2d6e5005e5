"""What a log's reading found: per-topic statistics and gaps, promised counts, undecodable
messages, unordered stamps, and the refusal of a log of which nothing can be decoded.

Everything here runs once per log, after the message loop, on whole arrays.
Findings become ``LogIssue``s appended to the build's list, in a fixed order
(``build`` calls them in turn); only ``refuse_if_unreadable`` raises.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..angles import wrap180_array
from ..errors import LogFormatError, MissingTypeError
from ..guess import is_ground_truth
from ..issues import LogIssue
from ..model import TopicInfo
from ..readers.base import Connection, RawLog
from ..topicmap import TopicMap
from .decode import Decoders

#: connection id -> (messages that failed, the first error)
Failures = dict[int, tuple[int, BaseException]]


def topic_stats(
    conns: dict[int, Connection], lt: np.ndarray, ca: np.ndarray, issues: list[LogIssue]
) -> tuple[tuple[TopicInfo, ...], dict[str, int]]:
    """TopicInfo per topic and the messages read per topic; gap findings on log time go to ``issues``.

    ``lt`` and ``ca``: every message's log time and connection id, in file order.
    """
    by_topic: dict[str, list[int]] = {}
    for cid, c in conns.items():
        by_topic.setdefault(c.topic, []).append(cid)
    # one sort by (topic, log time) instead of a mask and a sort per topic
    topic_ids = {t: k for k, t in enumerate(sorted(by_topic))}
    tid = _topic_index(conns, topic_ids, ca, issues)
    order = np.lexsort((lt, tid))
    st, sl = tid[order], lt[order]
    bounds = np.searchsorted(st, np.arange(len(topic_ids) + 1))
    t0 = int(lt.min()) if len(lt) else 0
    infos: list[TopicInfo] = []
    counts: dict[str, int] = {}
    for topic, k in topic_ids.items():
        ts = sl[bounds[k] : bounds[k + 1]]
        n = int(len(ts))
        counts[topic] = n
        rate = 0.0
        if n >= 2:
            span = (int(ts[-1]) - int(ts[0])) / 1e9
            rate = (n - 1) / span if span > 0 else 0.0
        if n >= 10:
            gap = _gap_issue(topic, ts, t0)
            if gap is not None:
                issues.append(gap)
        infos.append(TopicInfo(topic, conns[by_topic[topic][0]].msgtype, n, rate))
    return tuple(infos), counts


def _topic_index(
    conns: dict[int, Connection], topic_ids: dict[str, int], ca: np.ndarray, issues: list[LogIssue]
) -> np.ndarray:
    """Per message, the index of its topic in ``topic_ids`` (-1: a connection id the file does not define).

    Looked up by a search in the sorted ids that exist, never by a table
    sized by an id read from the file (one damaged byte can make it 2^32).
    Messages of undefined connections are reported as ``unknown-connection``.
    """
    known = np.asarray(sorted(conns), dtype=np.int64)
    of_known = np.asarray([topic_ids[conns[int(cid)].topic] for cid in known], dtype=np.int64)
    if not len(ca):
        return ca
    if not len(known):
        tid = np.full(len(ca), -1, dtype=np.int64)
    else:
        at = np.minimum(np.searchsorted(known, ca), len(known) - 1)
        tid = np.where(known[at] == ca, of_known[at], -1)
    stray = tid < 0
    if stray.any():
        ids = np.unique(ca[stray])
        shown = ", ".join(str(int(i)) for i in ids[:5]) + (", ..." if len(ids) > 5 else "")
        issues.append(
            LogIssue(
                "unknown-connection",
                f"{int(stray.sum())} message(s) of connection/channel id(s) {shown}, which the file does not "
                "define, were not read (damaged ids?)",
            )
        )
    return tid


def _gap_issue(topic: str, ts: np.ndarray, t0: int) -> LogIssue | None:
    """A ``gap`` finding when a topic's sorted log times ``ts`` pause far beyond its typical period."""
    dt = np.diff(ts)
    med = float(np.median(dt))
    limit = max(5.0 * med, 0.2e9)
    gaps = dt[dt > limit]
    if not len(gaps):
        return None
    j = int(np.argmax(dt))
    return LogIssue(
        "gap",
        f"{len(gaps)} gap(s) in log time longer than {limit / 1e9:.3g} s "
        f"(typical period {med / 1e9:.3g} s); longest {dt[j] / 1e9:.3f} s after "
        f"{(int(ts[j]) - t0) / 1e9:.3f} s",
        topic,
    )


def check_promised(raw: RawLog, counts: dict[str, int], issues: list[LogIssue]) -> None:
    """Compare the messages read per topic with what the file's index or metadata promises."""
    for topic, want in sorted(raw.promised.items()):
        have = counts.get(topic, 0)
        if have < want:
            where = "" if topic in counts else " (the storage has no such topic)"
            issues.append(
                LogIssue(
                    "fewer-messages",
                    f"read {have} of the {want} messages the index/metadata "
                    f"promises{where}: {want - have} stored messages were not read",
                    topic,
                )
            )
        elif have > want:
            issues.append(LogIssue("more-messages", f"read {have} messages, the index/metadata promises {want}", topic))


def check_failures(raw: RawLog, failures: Failures, issues: list[LogIssue]) -> None:
    """One ``undecodable`` finding per connection whose messages failed to decode or map."""
    for cid, (count, err) in failures.items():
        c = raw.connections.get(cid)
        issues.append(
            LogIssue(
                "undecodable",
                f"{count} message(s) could not be decoded or mapped (first: {type(err).__name__}: {err})",
                c.topic if c else None,
            )
        )


def refuse_if_unreadable(
    path: Path, raw: RawLog, decoders: Decoders, counts: dict[str, int], lost: dict[str, str]
) -> None:
    """A log with messages of which nothing at all can be decoded is an error, not an empty result."""
    reasons: list[tuple[Connection, str]] = []
    for c in raw.connections.values():
        if counts.get(c.topic, 0) == 0:
            continue
        if c.topic in lost:
            reasons.append((c, lost[c.topic]))
            continue
        des, why = decoders.make(c)
        if des is not None:
            return  # something is readable: the empty signals are reported as missing
        reasons.append((c, why))
    if not reasons:
        return
    c, why = reasons[0]
    more = f" (and {len(reasons) - 1} more topic(s))" if len(reasons) > 1 else ""
    if "serialization" in why:
        raise LogFormatError(path, f"no topic can be decoded: topic {c.topic}: {why}{more}")
    raise MissingTypeError(path, c.topic, c.msgtype or "?", f"no topic can be decoded{more}")


def check_series(frames: dict[str, pd.DataFrame], issues: list[LogIssue], chosen: TopicMap) -> None:
    """Non-monotonic and duplicate header stamps, per topic."""
    topic_of = {s.signal if s.signal != "ranges" else f"ranges:{s.probe}": s.topic for s in chosen.sources}
    groups: list[tuple[str, np.ndarray]] = []
    for name, df in frames.items():
        if df.empty:
            continue
        if name == "ranges":
            for p, g in df.groupby("probe", sort=False):
                groups.append((topic_of.get(f"ranges:{p}", f"ranges {p}"), g["stamp_ns"].to_numpy()))
        else:
            groups.append((topic_of.get(name, name), df["stamp_ns"].to_numpy()))
    for topic, st in groups:
        if len(st) < 2:
            continue
        d = np.diff(st)
        back, dup = int((d < 0).sum()), int((d == 0).sum())
        if back:
            issues.append(LogIssue("non-monotonic", f"{back} header stamp(s) earlier than the one before", topic))
        if dup:
            issues.append(
                LogIssue("duplicate", f"{dup} message(s) with the same header stamp as the one before", topic)
            )


def check_sweep(frames: dict[str, pd.DataFrame], issues: list[LogIssue], chosen: TopicMap) -> None:
    """A heading that steps by one constant angle per message is a scanning sonar head's angle, not the vehicle's.

    (A Tritech Micron's head steps 1.8 deg per ping; a compass never moves by the
    same angle to the hundredth of a degree message after message.)
    """
    src = next(iter(chosen.for_signal("heading")), None)
    hdg = frames.get("heading")
    # a simulator's truth turning at a steady rate (a helix) steps alike too, and is no sonar head
    if src is None or hdg is None or len(hdg) < 20 or is_ground_truth(src.topic):
        return
    # wrapped, so that the step across north is a step like the others
    d = wrap180_array(np.diff(hdg["heading_deg"].to_numpy(dtype=float)))
    step = float(np.median(d))
    if 0.5 <= abs(step) <= 20.0 and np.mean(np.abs(d - step) < 0.01) > 0.9:
        issues.append(
            LogIssue(
                "heading-suspect",
                f"the heading steps {step:+.2f} deg per message, as a scanning sonar head's angle does: "
                "map the vehicle's heading instead (Logs page map editor, or --topic-map)",
                src.topic,
            )
        )
