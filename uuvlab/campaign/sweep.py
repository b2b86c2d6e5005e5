"""Closed-loop sweeps: ``resim_sweep(logs, grid)`` and the ``uuvlab resim`` verb.

A sweep re-simulates every log once per setting of the grid (``uuvlab.resim``) and scores
each what-if into the campaign store as a campaign of its own, one per setting, so that
``uuvlab compare`` and the Campaign page read it like any scored campaign.
"""

from __future__ import annotations

import argparse
from typing import TextIO

from uuvlab.resim.cli import add_arguments
from uuvlab.resim.cli import run as run_one


def _cmd_resim(args: argparse.Namespace, out: TextIO | None = None) -> int:
    return run_one(args, out)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``resim`` verb."""
    p = sub.add_parser(
        "resim",
        help="re-simulate a log in closed loop with other settings (what-if), with a credibility verdict",
        description="Re-simulate LOG in the world it was recorded in (its scenario, or one reconstructed "
        "from its data): the recorded config (baseline, which says how far to trust the answer) and the "
        "what-if, both through the real onboard controller. Prints the recorded, baseline and what-if "
        "Table 6 rows. Exit 0: done; 2: unusable log or bad request.",
    )
    add_arguments(p)
    p.set_defaults(handler=_cmd_resim)
