"""``uuvlab inspect LOG``: what a log holds and how uuvlab would read it."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, TextIO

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
    ]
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


def run_inspect(path: str, topic_map: str | None, out: TextIO, *, cache: bool = True) -> int:
    """Open ``path`` and print its description to ``out``."""
    from . import open_log

    log = open_log(path, topic_map, cache=cache)
    out.write(describe(log))
    return 0


def _cmd(args: argparse.Namespace) -> int:
    return run_inspect(args.log, args.topic_map, sys.stdout, cache=not args.no_cache)


def add_inspect(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``uuvlab inspect``."""
    p = sub.add_parser("inspect", help="show a log's format, topics, the signal map uuvlab would use, and its issues")
    p.add_argument("log", help="a .bag, .mcap, .db3 file, a rosbag2 folder, or a .zip of one")
    p.add_argument("--topic-map", metavar="TOML", default=None, help="a topic map instead of the default/guessed one")
    p.add_argument("--no-cache", action="store_true", help="read the log even if a cached copy exists")
    p.set_defaults(handler=_cmd)
