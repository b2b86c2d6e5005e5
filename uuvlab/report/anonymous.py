"""What ``--anonymise`` takes out of a report, and the check that nothing of it is left.

An anonymised report names its runs by an alias (``run``, ``compared run 1``, ...), never by
file name: ground stations name logs by their wall-clock start (QGroundControl:
``2023-04-18 11-03-34.tlog``), so a file name is as private as a path. Before the page is
written, ``check_anonymous`` looks for every private text it knows of (paths, file names,
the start and end stamps, the start's date and time in the usual forms, any date or time in a
file name, this machine's host name) and refuses the page (``ReportError``) when one is left.
"""

from __future__ import annotations

import re
import socket
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import ReportError
from .manifest import wall_clock
from .page import BUNDLE_ID

if TYPE_CHECKING:
    from .content import RunContent

_DAY_NS = 86_400 * 10**9
_LONG_NUMBER = re.compile(r"(?<![\w.])\d{16,20}(?![\w.])")
#: a date (2023-04-18, 2023_04_18, 20230418) or a time of day (11-03-34, 11:03:34, 110334) in a name
_DATE_OR_TIME = re.compile(r"(?:19|20)\d\d[-_.]?[01]\d[-_.]?[0-3]\d|[0-2]\d[-_:.][0-5]\d[-_:.][0-5]\d")
#: a host name shorter than this is not looked for (two letters occur by chance in any page)
_HOST_MIN_CHARS = 4


def alias(index: int) -> str:
    """The name an anonymised report gives its run ``index`` (0: the reported one)."""
    return "run" if index == 0 else f"compared run {index}"


def _before_bundle(html: str) -> tuple[str, str]:
    """The page split where Plotly's bundle begins (its base64 is never rewritten or searched)."""
    head, sep, tail = html.partition(f'id="{BUNDLE_ID}"')
    return head, sep + tail


def scrub(html: str, runs: Sequence[RunContent]) -> str:
    """``html`` with every log path and file name written as its run's name (longest first)."""
    names: dict[str, str] = {}
    for r in runs:
        p = Path(r.log.meta.path)
        names[str(p.resolve())] = r.name
        names[str(p)] = r.name
        if len(p.name) > 2:
            names.setdefault(p.name, r.name)
    head, tail = _before_bundle(html)
    for text in sorted(names, key=len, reverse=True):
        head = head.replace(text, names[text])
    return head + tail


def _date_forms(stamp_ns: int) -> list[str]:
    """The stamp's date and time of day (UTC) as logs and ground stations write them."""
    t = datetime.fromtimestamp(stamp_ns / 1e9, tz=UTC)
    return [t.strftime(f) for f in ("%Y-%m-%d", "%Y_%m_%d", "%Y%m%d", "%H-%M-%S", "%H:%M:%S", "%H_%M_%S")]


def private_texts(runs: Sequence[RunContent]) -> list[str]:
    """The texts an anonymised report must not hold: each log's path (as given and resolved),
    its folder and file name, any date or time in that name, its start and end stamps (raw, as
    UTC, the start's date and time of day), and this machine's host name."""
    out: list[str] = []
    for r in runs:
        m = r.log.meta
        p = Path(m.path)
        out += [str(p), str(p.resolve()), str(p.parent.resolve()), p.name]
        if str(p.parent) not in ("", "."):
            out.append(str(p.parent))
        out += _DATE_OR_TIME.findall(p.name)
        out += [str(m.start_ns), str(m.end_ns), wall_clock(m.start_ns)[:19]]
        if m.start_ns > _DAY_NS:  # a boot-relative clock has no date to leak
            out += _date_forms(m.start_ns)
    host = socket.gethostname()
    if len(host) >= _HOST_MIN_CHARS:
        out += [host, host.split(".")[0]]
    return [t for t in dict.fromkeys(out) if len(t) > 2]


def check_anonymous(html: str, runs: Sequence[RunContent], log: str | Path) -> None:
    """Raise ``ReportError`` when the page outside Plotly's bundle holds a private text."""
    text, _ = _before_bundle(html)
    for private in private_texts(runs):
        if private in text:
            raise ReportError(log, f"the anonymised report would still hold {private!r}; not written")
    # any other absolute stamp: a number of nanoseconds within a day of a log's span
    spans = [(r.log.meta.start_ns - _DAY_NS, r.log.meta.end_ns + _DAY_NS) for r in runs]
    for m in _LONG_NUMBER.finditer(text):
        if any(lo <= int(m.group()) <= hi for lo, hi in spans):
            raise ReportError(log, f"the anonymised report would still hold the stamp {m.group()}; not written")
