"""``build_report``: one run (and the runs it is compared with) as one self-contained HTML page.

The page holds the Table 6 card, the replay verdict, the Mission page's plots,
the runs side by side (with ``compare``), the log issues and the manifest. The
same inputs give the same bytes (no time of making is written), so a report can
be checked by digest. ``anonymise`` leaves out file paths, absolute times and the
wall-clock start, and the page is checked for them before it is returned.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uuvlab.atomic import write_text_atomic

from . import figures as rfig
from . import sections
from .anonymous import alias, check_anonymous, scrub
from .content import gather
from .errors import ReportError
from .manifest import default_command, manifest
from .page import figure_block, page

if TYPE_CHECKING:
    import plotly.graph_objects as go

    from uuvlab.logs.model import TargetSchedule
    from uuvlab.logs.topicmap import TopicMap
    from uuvlab.metrics.score import ScoreSettings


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
    main_run = gather(log, settings, name=alias(0) if anonymise else name, topic_map=topic_map, target=target)
    others = (
        gather(p, settings, name=alias(i) if anonymise else None, topic_map=compare_map, target=target)
        for i, p in enumerate(compare, 1)
    )
    runs = [main_run, *others]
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
