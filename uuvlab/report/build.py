"""``build_report``: one run (and the runs it is compared with) as one self-contained HTML page.

The page holds the Table 6 card, the replay verdict, the Mission page's plots,
the runs side by side (with ``compare``), the log issues and the manifest. The
same inputs give the same bytes (no time of making is written), so a report can
be checked by digest. ``anonymise`` leaves out file paths, absolute times and the
wall-clock start, and the page is checked for them before it is returned.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uuvlab.atomic import write_text_atomic

from . import figures as rfig
from . import sections
from .content import RunContent, gather
from .errors import ReportError
from .manifest import default_command, manifest, wall_clock
from .page import BUNDLE_ID, figure_block, page

if TYPE_CHECKING:
    import plotly.graph_objects as go

    from uuvlab.logs.model import TargetSchedule
    from uuvlab.logs.topicmap import TopicMap
    from uuvlab.metrics.score import ScoreSettings


_DAY_NS = 86_400 * 10**9
_LONG_NUMBER = re.compile(r"(?<![\w.])\d{16,20}(?![\w.])")


@dataclass(frozen=True)
class Report:
    """A built report: the HTML page and its manifest (also embedded in the page)."""

    html: str
    manifest: dict[str, Any]
    figures: int

    def to_dict(self) -> dict[str, Any]:
        """The manifest, with the page's size and its number of figures."""
        return {**self.manifest, "html_bytes": len(self.html.encode()), "figures": self.figures}


def build_report(
    log: str | Path,
    compare: Sequence[str | Path] = (),
    *,
    anonymise: bool = False,
    command: str | None = None,
    settings: ScoreSettings | None = None,
    name: str | None = None,
    topic_map: TopicMap | None = None,
    target: TargetSchedule | None = None,
    compare_map: TopicMap | None = None,
) -> Report:
    """The report of the log at ``log``, with the runs at ``compare`` beside it.

    ``command`` is the command line written in the manifest (default: the
    ``uuvlab report`` line that makes this report); ``settings`` the scoring
    settings (default: those ``uuvlab score`` would use for each log); ``name`` and
    ``topic_map`` the reported log's name and topic map, ``target`` the target of every
    log that records none (see ``content.gather``); ``compare_map`` the topic map of the
    ``compare`` runs (None: the contract, with guesses).
    Raises what opening, scoring or replaying a log raises (one line naming the
    file), and ``ReportError`` when an anonymised page would still hold a path or
    an absolute time.
    """
    main_run = gather(log, settings, name=name, topic_map=topic_map, target=target)
    runs = [main_run, *(gather(p, settings, topic_map=compare_map, target=target) for p in compare)]
    if command is None:
        names = [r.name if anonymise else str(p) for r, p in zip(runs, (log, *compare), strict=True)]
        command = default_command(names[0], names[1:], "report.html", anonymise=anonymise)
    man = manifest(runs, command, anonymise)
    counter = itertools.count()

    def add(fig: go.Figure) -> str:
        return figure_block(fig, next(counter))

    main = runs[0]
    body = [sections.table6_section(main)]
    body.append(sections.replay_section(main, add, rfig.divergence_figure(main), anonymise))
    truth = main.log.ground_truth
    has_offset = bool(truth["lateral_offset_m"].notna().any()) if len(truth) else False
    body.append(sections.mission_section(rfig.mission_figures(main), add, not truth.empty, has_offset))
    if len(runs) > 1:
        body.append(sections.compare_section(runs, add, rfig.compare_figure(runs)))
    body.append(sections.issues_section(runs))
    body.append(sections.manifest_section(man))
    title = f"uuvlab report: {main.name}" + (f" (and {len(runs) - 1} compared)" if len(runs) > 1 else "")
    html = page(title, "\n".join(body), man)
    if anonymise:
        html = scrub(html, runs)
        check_anonymous(html, runs, log)
    return Report(html=html, manifest=man, figures=next(counter))


def _private(runs: Sequence[RunContent]) -> list[str]:
    """The texts an anonymised report must not hold: each log's path (as given and
    resolved), its folder, and its start and end stamps (raw and as UTC)."""
    out: list[str] = []
    for r in runs:
        m = r.log.meta
        p = Path(m.path)
        out += [str(p), str(p.resolve()), str(p.parent.resolve())]
        if str(p.parent) not in ("", "."):
            out.append(str(p.parent))
        out += [str(m.start_ns), str(m.end_ns), wall_clock(m.start_ns)[:19]]
    return [t for t in dict.fromkeys(out) if len(t) > 1]


def scrub(html: str, runs: Sequence[RunContent]) -> str:
    """``html`` with every log path written as the log's name (longest paths first)."""
    names: dict[str, str] = {}
    for r in runs:
        p = Path(r.log.meta.path)
        names[str(p.resolve())] = r.name
        names[str(p)] = r.name
    for path in sorted(names, key=len, reverse=True):
        html = html.replace(path, names[path])
    return html


def check_anonymous(html: str, runs: Sequence[RunContent], log: str | Path) -> None:
    """Raise ``ReportError`` when the page outside Plotly's bundle holds a private text."""
    text = html.split(f'id="{BUNDLE_ID}"', 1)[0]
    for private in _private(runs):
        if private in text:
            raise ReportError(log, f"the anonymised report would still hold {private!r}; not written")
    # any other absolute stamp: a number of nanoseconds within a day of a log's span
    spans = [(r.log.meta.start_ns - _DAY_NS, r.log.meta.end_ns + _DAY_NS) for r in runs]
    for m in _LONG_NUMBER.finditer(text):
        if any(lo <= int(m.group()) <= hi for lo, hi in spans):
            raise ReportError(log, f"the anonymised report would still hold the stamp {m.group()}; not written")


def write_report(report: Report, html_out: str | Path, pdf_out: str | Path | None = None) -> Path:
    """Write the page to ``html_out`` (whole or not at all) and, with ``pdf_out``, its PDF print."""
    out = Path(html_out)
    try:
        write_text_atomic(out, report.html)
    except OSError as err:
        raise ReportError(out, f"cannot be written: {err.strerror or err}") from err
    if pdf_out is not None:
        from .pdf import print_pdf

        print_pdf(out, Path(pdf_out))
    return out
