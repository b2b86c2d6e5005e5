"""The ``uuvlab`` command line: parses, calls the library, prints.

One handler around every verb: a ``UuvlabError`` (and an argument error)
becomes one line on stderr and exit status 2; anything else is a bug in
uuvlab: one line "uuvlab VERB: internal error, please report: <class: message>"
and exit status 3, with the traceback only under ``--debug``. No traceback
reaches the user otherwise.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from collections.abc import Callable
from typing import NoReturn

from uuvlab.campaign.check_cli import register as _add_check
from uuvlab.campaign.cli import register as _add_campaign
from uuvlab.campaign.diff import register as _add_diff
from uuvlab.campaign.sweep import add_sweep
from uuvlab.cliargs import Subparsers
from uuvlab.errors import UuvlabError
from uuvlab.live.cli import register as _add_live_test
from uuvlab.live.play_cli import register as _add_play
from uuvlab.logs.inspect import add_inspect as _add_inspect
from uuvlab.replay.cli import register as _add_replay
from uuvlab.report.cli import register as _add_report
from uuvlab.resim.cli import register as _register_resim
from uuvlab.sim.cli import register as _add_simulate

Handler = Callable[[argparse.Namespace], int]


def _cmd_demo(args: argparse.Namespace) -> int:
    from uuvlab.demo import run_demo

    run_demo(sys.stdout, target_deg=args.target)
    return 0


def _add_demo(sub: Subparsers) -> None:
    p = sub.add_parser("demo", help="run the onboard controller over a scripted scenario and print plans and thrusts")
    p.add_argument("--target", type=float, default=0.0, help="target heading in degrees (default 0)")
    p.set_defaults(handler=_cmd_demo)


def _add_resim(sub: Subparsers) -> None:
    """``resim``: the verb of uuvlab.resim, with campaign's --sweep (into the results store) on top."""
    add_sweep(_register_resim(sub))


# Each entry adds one verb; modules are imported only when their verb runs.
REGISTRARS: list[Callable[[Subparsers], None]] = [
    _add_demo,
    _add_campaign,
    _add_check,
    _add_inspect,
    _add_simulate,
    _add_replay,
    _add_resim,
    _add_report,
    _add_live_test,
    _add_play,
    _add_diff,
]


#: The install extra that brings each third-party module, for the message a bare install
#: (the vehicle's package only) gives when a verb needs more.
EXTRA_OF: dict[str, str] = {
    **dict.fromkeys(("numpy", "pandas", "pyarrow", "rosbags", "mcap", "mcap_ros1", "mcap_ros2"), "analysis"),
    **dict.fromkeys(("zstandard", "lz4", "ruamel", "pymavlink", "numba", "apsw", "yaml"), "analysis"),
    **dict.fromkeys(("duckdb", "dask", "distributed", "tqdm"), "campaign"),
    **dict.fromkeys(("plotly", "streamlit"), "dashboard"),
    **dict.fromkeys(("rclpy", "rosidl_adapter", "rosgraph_msgs", "sensor_msgs", "std_msgs"), "ros2"),
}


USAGE_EXIT, INTERNAL_EXIT = 2, 3


#: the longest message printed: a message quoting a 160 KB argument is no message
MESSAGE_MAX_CHARS = 2000


def one_line(text: object) -> str:
    """``text`` on one line (a message may quote a multi-line value from a file), cut to MESSAGE_MAX_CHARS."""
    line = " ".join(str(text).split())
    if len(line) <= MESSAGE_MAX_CHARS:
        return line
    return f"{line[:MESSAGE_MAX_CHARS]}... ({len(line)} characters in all)"


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (no usage block) and exit status 2."""

    def error(self, message: str) -> NoReturn:
        """Print ``PROG: error: MESSAGE (see PROG --help)`` and exit 2."""
        self.exit(USAGE_EXIT, f"{self.prog}: error: {one_line(message)} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every verb (each also takes ``--debug``)."""
    parser: argparse.ArgumentParser = OneLineParser(
        prog="uuvlab", description="Log replay and post-mission analysis for tunnel UUVs."
    )
    debug_help = "on an internal error, print the traceback too"
    parser.add_argument("--debug", action="store_true", help=debug_help)
    sub = parser.add_subparsers(dest="verb", metavar="VERB")  # verb parsers are OneLineParsers too
    sub.required = True
    for add in REGISTRARS:
        add(sub)
    for verb_parser in sub.choices.values():
        # SUPPRESS: `uuvlab VERB --debug` sets it, and without it the global flag's value stays.
        verb_parser.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=debug_help)
    return parser


def _missing_extra(verb: str, err: ModuleNotFoundError) -> int | None:
    """The one-line message for a module a bare install lacks (exit 2); None for any other module."""
    extra = EXTRA_OF.get((err.name or "").split(".")[0])
    if extra is None:
        return None
    print(
        f"uuvlab {verb}: error: needs the [{extra}] extra (no module {err.name!r}): pip install 'uuvlab[{extra}]'",
        file=sys.stderr,
    )
    return USAGE_EXIT


def _internal(verb: str, err: BaseException, debug: bool) -> int:
    """A bug: one line (and the traceback with --debug), exit 3."""
    if debug:
        traceback.print_exception(err, file=sys.stderr)
    print(f"uuvlab {verb}: internal error, please report: {type(err).__name__}: {one_line(err)}", file=sys.stderr)
    return INTERNAL_EXIT


def run_verb(args: argparse.Namespace) -> int:
    """Run the parsed verb under the one top-level handler; its exit status."""
    handler: Handler = args.handler
    verb, debug = args.verb, bool(getattr(args, "debug", False))
    try:
        return handler(args)
    except UuvlabError as err:
        print(f"uuvlab {verb}: error: {one_line(err)}", file=sys.stderr)
        return USAGE_EXIT
    except KeyboardInterrupt:
        print(f"uuvlab {verb}: interrupted", file=sys.stderr)
        return 130
    except ModuleNotFoundError as err:
        code = _missing_extra(verb, err)
        return _internal(verb, err, debug) if code is None else code
    except BrokenPipeError:
        # The reader went away (`uuvlab ... | head`): stop quietly; Python would still try to flush.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except Exception as err:  # noqa: BLE001 - the top-level handler: every other error is a bug, said in one line
        return _internal(verb, err, debug)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``uuvlab`` console script."""
    args = build_parser().parse_args(argv)
    return run_verb(args)


if __name__ == "__main__":
    sys.exit(main())
