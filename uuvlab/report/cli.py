"""The ``report`` verb (registered in ``uuvlab.cli``): a run as one HTML file to hand on.

Exit 0 when the report is written; 2 (one line naming the file) when a log cannot
be opened, scored or replayed, or an output cannot be written or printed.
"""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from uuvlab.cliargs import OutputGuard, Subparsers
from uuvlab.errors import UsageError
from uuvlab.logs.detect import accepted_logs


def register(sub: Subparsers) -> None:
    """Add the ``report`` verb."""
    p = sub.add_parser(
        "report",
        help="one self-contained HTML report of a run (Table 6, replay verdict, Mission plots, manifest)",
        description="Write one HTML file that opens without network (Plotly embedded): LOG's Table 6 card, "
        "its replay verdict, the Mission plots, the runs of --compare side by side, the log issues and a "
        "manifest (log names and sha256, uuvlab version, config, window, thresholds, this command). "
        "Exit 0: written; 2: unusable input or output.",
    )
    p.add_argument("log", help=f"a log: {accepted_logs()}, or a rosbag2 folder")
    p.add_argument("--compare", action="append", default=[], metavar="LOG", help="a run to show beside; repeatable")
    p.add_argument("--html", type=Path, required=True, metavar="OUT.html", help="the report (replaced if it exists)")
    p.add_argument("--pdf", type=Path, metavar="OUT.pdf", help="also print it to PDF with headless Chromium")
    p.add_argument(
        "--topic-map",
        metavar="TOML",
        help="the topic map of LOG and every --compare run (as score takes it; see uuvlab inspect --suggest-map)",
    )
    p.add_argument(
        "--target-deg",
        metavar="DEG|T:DEG,...",
        help="target heading for logs without one: fixed (45) or a schedule (0:45,60:90; t in s from the start)",
    )
    p.add_argument(
        "--anonymise",
        "--anonymize",
        dest="anonymise",
        action="store_true",
        help="leave out file paths, absolute times and the wall-clock start (a report for a client)",
    )
    p.set_defaults(handler=run)


def _command(args: argparse.Namespace) -> str:
    """The command line of this report, as the manifest records it (names only when anonymised)."""

    def shown(path: str | Path) -> str:
        return Path(path).name if args.anonymise else str(path)

    argv = ["uuvlab", "report", shown(args.log)]
    for other in args.compare:
        argv += ["--compare", shown(other)]
    argv += ["--html", shown(args.html)]
    if args.pdf is not None:
        argv += ["--pdf", shown(args.pdf)]
    if args.topic_map is not None:
        argv += ["--topic-map", shown(args.topic_map)]
    if args.target_deg is not None:
        argv += ["--target-deg", args.target_deg]
    if args.anonymise:
        argv.append("--anonymise")
    return shlex.join(argv)


def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse an output that is one of the input logs or lies in a folder that does not exist."""
    guard = OutputGuard.of((args.log, *args.compare))
    for flag, out in (("--html", args.html), ("--pdf", args.pdf)):
        if out is None:
            continue
        guard.check(flag, out)
        if not out.resolve().parent.is_dir():
            raise UsageError(f"{out}: its folder {out.parent} does not exist")


def run(args: argparse.Namespace) -> int:
    """Build and write the report; print where it went."""
    from uuvlab.report.build import build_report, write_report

    _check_outputs(args)
    from uuvlab.logs.model import target_option
    from uuvlab.logs.topicmap import load_map

    target = target_option(args.target_deg)
    topic_map = None if args.topic_map is None else load_map(args.topic_map)  # a bad map: one line, before reading
    report = build_report(
        args.log,
        args.compare,
        anonymise=args.anonymise,
        command=_command(args),
        target=target,
        topic_map=topic_map,
        compare_map=topic_map,
    )
    write_report(report, args.html, args.pdf)
    size_mb = len(report.html.encode()) / 1e6
    print(f"wrote {args.html} ({size_mb:.1f} MB, {report.figures} figures)")
    if args.pdf is not None:
        print(f"wrote {args.pdf}")
    return 0
