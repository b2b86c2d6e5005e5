"""The download button of a page's HTML report (``uuvlab report`` of the page's log).

The report is built only when the button is clicked (Streamlit's deferred
download: a callable run on its own thread), so drawing a page costs nothing
more; a built report is kept (``functools.lru_cache``, by the log's digest and
topic map) so a second click, or another page's button, is served at once.
The callable uses no Streamlit command: it runs outside the page's script.
"""

from __future__ import annotations

import functools
import html
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import appkit
import streamlit as st

from uuvlab.errors import UuvlabError
from uuvlab.report.manifest import default_command

if TYPE_CHECKING:
    from uuvlab.workspace import LogEntry


@functools.lru_cache(maxsize=8)
def _report_html(
    path: str,
    sha256: str,
    name: str,
    map_text: str,
    anonymise: bool,
    target_deg: float | None,
    compare: tuple[tuple[str, str], ...] = (),
) -> bytes:
    """The report of one library log as UTF-8 bytes (``sha256`` and ``map_text`` key the cache);
    ``compare``: (path, sha256) of the runs shown beside it."""
    from uuvlab.logs.model import parse_target
    from uuvlab.logs.topicmap import parse_map
    from uuvlab.report.anonymous import alias
    from uuvlab.report.build import build_report

    tm = parse_map(map_text, f"topic map of {name}") if map_text else None
    # anonymised, the runs are their aliases everywhere (an upload's name can be its date and time)
    out = report_file_name(alias(0) if anonymise else name)
    shown = alias(0) if anonymise else path
    others = [p for p, _ in compare]
    shown_others = [alias(i) if anonymise else p for i, p in enumerate(others, 1)]
    command = default_command(shown, shown_others, out, anonymise=anonymise)
    target = None if target_deg is None else parse_target(target_deg)
    if target is not None:
        command += f" --target-deg {target_deg:g}"
    report = build_report(path, others, anonymise=anonymise, command=command, name=name, topic_map=tm, target=target)
    return report.html.encode()


def report_file_name(name: str) -> str:
    """The file name offered for a log's report: ``<log name without its suffix>-report.html``."""
    stem = Path(name).stem if Path(name).suffix else name
    return f"{stem}-report.html"


def _built_or_refusal(
    path: str,
    sha256: str,
    name: str,
    map_text: str,
    anonymise: bool,
    target_deg: float | None,
    compare: tuple[tuple[str, str], ...] = (),
) -> bytes:
    """The report, or (a log the report cannot be made of) a page saying why in one line."""
    try:
        return _report_html(path, sha256, name, map_text, anonymise, target_deg, compare)
    except UuvlabError as err:  # e.g. a log without compass data: said in the file, never a traceback
        line = html.escape(appkit.one_line(getattr(err, "problem", None) or err))
        return f"<!DOCTYPE html><meta charset='utf-8'><p>No report of {html.escape(name)}: {line}</p>".encode()


def report_data(entry: LogEntry, anonymise: bool = False, compare: Sequence[LogEntry] = ()) -> Callable[[], bytes]:
    """The callable that builds (or returns the kept) report of ``entry``, ``compare``'s runs beside it."""
    map_path = appkit.workspace().map_path(entry.sha256)
    map_text = map_path.read_text(encoding="utf-8") if map_path else ""
    # the Mission page's fixed target for a heading-only log (its number input's key), so the
    # report scores the run as the page does
    target = st.session_state.get(f"target_{entry.sha256}")
    target_deg = float(target) if isinstance(target, int | float) else None
    others = tuple((e.path, e.sha256) for e in compare)
    return functools.partial(
        _built_or_refusal, entry.path, entry.sha256, entry.name, map_text, anonymise, target_deg, others
    )


def report_download(target: LogEntry | str | None, key: str, compare: Sequence[LogEntry] = ()) -> None:
    """A "Download report (HTML)" button for ``target``, with an "anonymised" toggle beside it.

    ``target`` is a library entry, or the path of a log (a campaign's run: found in
    the library, or added to it as the Mission page's "open" does); None draws nothing.
    ``compare``: library entries shown beside it (the report's "Runs side by side", e.g.
    the Compare page's other runs).
    ``key`` tells the page's widgets apart (one per page). The file opens in any
    browser without network: Table 6, replay verdict, Mission plots and manifest.
    """
    if target is None:
        return
    entry = appkit.workspace().register(target) if isinstance(target, str) else target
    c1, c2 = st.columns([1, 2])
    anonymise = c2.toggle(
        "anonymised (no paths, no absolute times)",
        key=f"{key}_anonymise",
        help="leave out file paths, absolute times and the wall-clock start: a report for a client",
    )
    c1.download_button(
        "Download report (HTML)",
        data=report_data(entry, anonymise, compare),
        file_name=report_file_name(entry.name),
        mime="text/html",
        key=f"{key}_download",
        on_click="ignore",
        help="one self-contained HTML file (uuvlab report): Table 6, replay verdict, Mission plots, manifest",
    )
