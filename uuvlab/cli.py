"""The ``uuvlab`` command line: parses, calls the library, prints.

Every ``UuvlabError`` becomes one line on stderr and exit status 2; no
traceback reaches the user.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from typing import TypeAlias

from uuvlab.campaign.cli import register as _add_campaign
from uuvlab.errors import UuvlabError
from uuvlab.live.cli import register as _add_live_test
from uuvlab.logs.inspect import add_inspect as _add_inspect
from uuvlab.replay.cli import register as _add_replay
from uuvlab.sim.cli import register as _add_simulate

Handler = Callable[[argparse.Namespace], int]
# A string: argparse's subparsers action is generic only to type checkers.
Subparsers: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"


def _cmd_demo(args: argparse.Namespace) -> int:
    from uuvlab.demo import run_demo

    run_demo(sys.stdout, target_deg=args.target)
    return 0


def _add_demo(sub: Subparsers) -> None:
    p = sub.add_parser("demo", help="run the onboard controller over a scripted scenario and print plans and thrusts")
    p.add_argument("--target", type=float, default=0.0, help="target heading in degrees (default 0)")
    p.set_defaults(handler=_cmd_demo)


# Each entry adds one verb; modules are imported only when their verb runs.
REGISTRARS: list[Callable[[Subparsers], None]] = [
    _add_demo,
    _add_campaign,
    _add_inspect,
    _add_simulate,
    _add_replay,
    _add_live_test,
]


#: The install extra that brings each third-party module, for the message a bare install
#: (the vehicle's package only) gives when a verb needs more.
EXTRA_OF: dict[str, str] = {
    **dict.fromkeys(("numpy", "pandas", "pyarrow", "rosbags", "mcap", "mcap_ros1", "mcap_ros2"), "analysis"),
    **dict.fromkeys(("zstandard", "lz4", "ruamel"), "analysis"),
    **dict.fromkeys(("duckdb", "dask", "distributed", "tqdm"), "campaign"),
    **dict.fromkeys(("plotly", "streamlit"), "dashboard"),
}


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every verb."""
    parser = argparse.ArgumentParser(prog="uuvlab", description="Log replay and post-mission analysis for tunnel UUVs.")
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    sub.required = True
    for add in REGISTRARS:
        add(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``uuvlab`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    handler: Handler = args.handler
    try:
        return handler(args)
    except UuvlabError as err:
        print(f"uuvlab {args.verb}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"uuvlab {args.verb}: interrupted", file=sys.stderr)
        return 130
    except ModuleNotFoundError as err:
        extra = EXTRA_OF.get((err.name or "").split(".")[0])
        if extra is None:
            raise
        print(
            f"uuvlab {args.verb}: error: needs the [{extra}] extra (no module {err.name!r}): "
            f"pip install 'uuvlab[{extra}]'",
            file=sys.stderr,
        )
        return 2
    except BrokenPipeError:
        # The reader went away (`uuvlab ... | head`): stop quietly; Python would still try to flush.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
