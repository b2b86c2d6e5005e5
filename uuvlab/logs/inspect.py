"""``uuvlab inspect LOG``: what a log holds and how uuvlab would read it."""

from __future__ import annotations

import argparse
import struct
import sys
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from uuvlab.cliargs import Subparsers

from .detect import accepted_logs
from .issues import NO_MESSAGES
from .summary import IndexSummary, read_summary
from .units import thrust_label

if TYPE_CHECKING:  # pandas is heavy: the CLI imports this module to register the verb
    from .model import MissionLog


def describe(log: MissionLog) -> str:
    """A human-readable report: format, span, topics, the signal map (guesses, gaps), issues."""
    m = log.meta
    out: list[str] = [
        f"log:       {m.path}",
        f"format:    {m.format}",
        f"sha256:    {m.sha256}",
        f"duration:  {m.duration_s:.3f} s ({m.message_count} messages, start {m.start_ns} ns)",
        *([f"empty:     {NO_MESSAGES}: nothing to score, replay or report"] if m.message_count == 0 else []),
        f"checksums: {checksum_note(Path(m.path), m.format)}",
        f"time base: {m.time_note or m.time_base}",
    ]
    if len(log.thrusters):
        out.append(f"thrusters: {thrust_label(m.thrust_unit)}")
    if log.software_version:
        out.append(f"software:  {log.software_version}")
    out.append("")
    out.append(f"topics ({len(m.topics)}):")
    width = max((len(t.name) for t in m.topics), default=5)
    twidth = max((len(t.msgtype) for t in m.topics), default=4)
    for t in m.topics:
        out.append(f"  {t.name:<{width}}  {t.msgtype:<{twidth}}  {t.count:>8}  {t.rate_hz:8.2f} Hz")
    out.append("")
    out.append("signals:")
    for name, df in log.tables.items():
        out.append(f"  {name:<13} {len(df):>8} rows")
    out.append("")
    out.append("signal map:")
    out += ["  " + line for line in log.signal_map.to_toml().splitlines()]
    out.append("")
    out.append(f"issues ({len(log.issues)}):" if log.issues else "issues: none")
    out += [f"  - {i}" for i in log.issues]
    return "\n".join(out) + "\n"


_NONE = {
    "ros1": "none: ROS 1 bags carry no checksums (damage shows only where it breaks the structure)",
    "ros2-sqlite3": "none: the sqlite3 storage carries no checksums (damage shows only where it breaks the structure)",
    "dataflash": "none: DataFlash records carry no checksums (a damaged record header is skipped, a damaged value not found)",
    # not none, but known without looking at the file: every MAVLink packet carries a CRC
    "tlog": "MAVLink packet CRCs, checked while reading (packets failing them are BAD_DATA, counted as bad-data)",
}
_REC = struct.Struct("<BQ")


def checksum_note(path: Path, fmt: str) -> str:
    """What the file offers to check its bytes against: nothing (ROS 1, sqlite3, MCAP with CRC 0) or CRCs."""
    base = fmt.removeprefix("zip:")
    if base in _NONE:
        return _NONE[base]
    if fmt.startswith("zip:"):
        return "MCAP CRCs are checked while reading where the file has them (not inspected inside a zip)"
    files = sorted(path.glob("*.mcap")) if path.is_dir() else [path]
    if not files:
        return "not inspected (compressed storage file: the zstd frames' own checks only)"
    with_crc = total = 0
    for f in files:
        a, b = _chunk_crcs(f)
        with_crc, total = with_crc + a, total + b
    if total == 0:
        return "none: no MCAP chunks to check"
    if with_crc == 0:
        return f"none: the CRCs of all {total} MCAP chunks are 0 (the writer did not compute them)"
    if with_crc < total:
        return f"partial: {with_crc} of {total} MCAP chunks carry a CRC (checked); the others cannot be checked"
    return f"MCAP chunk CRCs, checked while reading ({total} chunk{'s' if total > 1 else ''})"


def _chunk_crcs(path: Path) -> tuple[int, int]:
    """(chunks with a non-zero CRC, chunks) of an MCAP file, from the record headers only."""
    with_crc = total = 0
    try:
        with path.open("rb") as f:
            end = f.seek(0, 2)
            pos = 8
            while pos + 9 <= end:
                f.seek(pos)
                op, length = _REC.unpack(f.read(9))
                if op == 0x06:
                    f.seek(pos + 9 + 24)
                    total += 1
                    with_crc += struct.unpack("<I", f.read(4))[0] != 0
                elif op in (0x0F, 0x02):  # data end, footer: no chunks after it
                    break
                pos += 9 + length
    except (OSError, struct.error):
        pass  # a damaged tail: the reading reported it; count what was seen
    return with_crc, total


def describe_index(path: Path, s: IndexSummary) -> str:
    """The report of a log from its index alone: format, span, topics with counts and mean rates.

    No signal map: guessing one imports the topic maps, and with them numpy
    (``contract``), which costs more than the whole answer; ``--verify`` shows it.
    """
    duration = (s.end_ns - s.start_ns) / 1e9
    out = [
        f"log:       {path}",
        f"format:    {s.format}",
        f"read:      {s.source} only, no message read (--verify reads every message, checks these counts "
        "and lists what it finds)",
        f"duration:  {duration:.3f} s ({s.message_count} messages, start {s.start_ns} ns)",
        *([f"empty:     {NO_MESSAGES}: nothing to score, replay or report"] if s.message_count == 0 else []),
        f"checksums: {checksum_note(path, s.format)}",
        "",
        f"topics ({len(s.topics)}):",
    ]
    width = max((len(t.name) for t in s.topics), default=5)
    twidth = max((len(t.msgtype) for t in s.topics), default=4)
    for t in s.topics:
        rate = (t.count - 1) / duration if t.count >= 2 and duration > 0 else 0.0
        out.append(f"  {t.name:<{width}}  {t.msgtype:<{twidth}}  {t.count:>8}  {rate:8.2f} Hz")
    out.append(
        "  (rates: (count - 1) / the log's duration; --verify gives each topic's own, the signal map and issues)"
    )
    return "\n".join(out) + "\n"


def _index_only(path: str, out: TextIO) -> bool:
    """Print the report from the log's index when it has one (True), else nothing (False)."""
    p = Path(path)
    from importlib.util import find_spec

    if find_spec("pyarrow") is None:  # inspect is an [analysis] verb whichever way it answers
        raise ModuleNotFoundError("No module named 'pyarrow'", name="pyarrow")
    s = read_summary(p)
    if s is None:
        return False
    out.write(describe_index(p, s))
    return True


def run_inspect(
    path: str,
    topic_map: str | None,
    out: TextIO,
    *,
    cache: bool = True,
    suggest: bool = False,
    index: bool = False,
) -> int:
    """Open ``path`` and print its description to ``out`` (``suggest``: a complete topic map for it instead).

    ``index``: answer from the log's index, summary or metadata when it has
    one, reading no message (a log without one is read as usual).
    """
    if index and _index_only(path, out):
        return 0
    from . import open_log

    log = open_log(path, topic_map, cache=cache)
    if suggest:
        from .suggest import suggest_map

        out.write(suggest_map({t.name: t.msgtype for t in log.meta.topics}, log.meta.path))
        return 0
    out.write(describe(log))
    return 0


def _cmd(args: argparse.Namespace) -> int:
    # reading is asked for by --verify, and implied by what needs the messages (a map, a suggestion, --no-cache)
    index = not (args.verify or args.no_cache or args.suggest_map or args.topic_map)
    return run_inspect(
        args.log, args.topic_map, sys.stdout, cache=not args.no_cache, suggest=args.suggest_map, index=index
    )


def add_inspect(sub: Subparsers) -> None:
    """Register ``uuvlab inspect``."""
    p = sub.add_parser(
        "inspect",
        help="show a log's format, topics and counts (from its index); --verify: also the signal map and issues",
    )
    p.add_argument("log", help=f"a log: {accepted_logs()}, or a rosbag2 folder")
    p.add_argument("--topic-map", metavar="TOML", default=None, help="a topic map instead of the default/guessed one")
    p.add_argument("--no-cache", action="store_true", help="read the log even if a cached copy exists")
    p.add_argument(
        "--verify",
        action="store_true",
        help="read every message (checking the index's counts, listing issues) even where an index answers",
    )
    p.add_argument(
        "--suggest-map", action="store_true", help="print a complete TOML topic map for the log, alternatives commented"
    )
    p.set_defaults(handler=_cmd)
