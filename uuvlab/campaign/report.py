"""Campaign reports: a CSV (one row per run) and a self-contained HTML scoreboard.

Both are built from the store's ``runs`` rows (``ResultStore.runs``), written
to a temporary name in the target folder and moved into place when complete;
an existing output is refused unless ``overwrite`` is set.
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from uuvlab.atomic import write_text_atomic
from uuvlab.logs.errors import OutputExistsError
from uuvlab.metrics.catalog import FIGURE_NAMES
from uuvlab.metrics.format import fmt_value

from .errors import StoreError
from .verdict import ERROR, FAIL, NOT_EVALUATED, PASS, as_expected, reason_text, verdict

#: The leading CSV columns (the rest of the figures follow).
CSV_LEAD = (
    "campaign",
    "run_key",
    "path",
    "sha256",
    "case_name",
    "expected",
    "status",
    "error",
    "error_class",
    "passed",
    "max_abs_deviation_deg",
    "mean_deviation_deg",
    "std_deviation_deg",
    "settling_time_s",
)
CSV_TAIL = (
    "failures",
    "config_hash",
    "code_version",
    "software_version",
    "controller_config_hash",
    "log_format",
    "hash_s",
    "read_s",
    "score_s",
    "cpu_s",
    "scored_at",
)


def csv_frame(runs: pd.DataFrame) -> pd.DataFrame:
    """The report columns of ``runs`` rows, in report order (plus ``as_expected``)."""
    cols = list(CSV_LEAD) + [c for c in FIGURE_NAMES if c not in CSV_LEAD] + list(CSV_TAIL)
    out = runs.reindex(columns=cols).copy()
    expected = [as_expected(s, p, e) for s, p, e in zip(out["status"], out["passed"], out["expected"])]
    out.insert(cols.index("passed") + 1, "as_expected", expected)
    return out


def write_atomic(path: str | Path, text: str, *, overwrite: bool = False) -> Path:
    """Write ``text`` to ``path`` via a temporary file in the same folder."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise OutputExistsError(path, "exists already (pass --force to replace it)")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise StoreError(path, f"folder {folder} does not exist")
    return write_text_atomic(path, text)


def write_csv(runs: pd.DataFrame, path: str | Path, *, overwrite: bool = False) -> Path:
    """One row per run: ``path, sha256, max_abs_deviation_deg, mean_deviation_deg,
    std_deviation_deg, settling_time_s, passed`` and the other figures."""
    return write_atomic(path, csv_frame(runs).to_csv(index=False), overwrite=overwrite)


#: The page fits a 1280 px wide window: a fixed layout over the body's width, long names and
#: reasons wrapped inside their cells (``overflow-wrap: anywhere``) instead of widening the table.
_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:1.5em;color:#222;max-width:1232px}
h1{font-size:1.4em}table{border-collapse:collapse;font-size:.85em;table-layout:fixed;width:100%}
th,td{border:1px solid #ccc;padding:.25em .4em;text-align:right;overflow-wrap:anywhere;vertical-align:top}
th{background:#f0f0f0;font-weight:600}col.run{width:15%}col.why{width:25%}col.res{width:8%}
td.l{text-align:left}.pass{background:#d9f2d9;font-weight:bold}.fail{background:#f8d0d0;font-weight:bold}
.error{background:#fde9c8;font-weight:bold}.not-evaluated{background:#e4e4f4;font-weight:bold}
.note{color:#666;font-size:.85em}
"""


def _num(value: Any, digits: int = 3) -> str:
    """A figure as the CLI shows it (``fmt_value``), an en dash where there is none."""
    text = fmt_value(value, digits)
    return "&ndash;" if text == "-" else text


def _frac(value: Any) -> str:
    """A share as a percentage with one decimal."""
    if fmt_value(value) == "-":
        return "&ndash;"
    return f"{100.0 * float(value):.1f} %"


def _text(value: Any) -> str:
    """A text cell, escaped; empty for the store's NULL (which reads back as None or NaN)."""
    return "" if value is None or (isinstance(value, float) and pd.isna(value)) else html.escape(str(value))


def _row_html(r: Any, result: str) -> str:
    """One ``<tr>`` of the scoreboard for a ``runs`` row (an ``itertuples`` record)."""
    exp = as_expected(r.status, r.passed, r.expected)
    exp_text = "" if exp is None else ("yes" if exp else "<b>no</b>")
    why = reason_text(r.status, r.error, getattr(r, "failures", None), getattr(r, "not_evaluated_reason", None))
    return (
        "<tr>"
        f'<td class="l">{html.escape(str(r.run_key))}<br><span class="note">{html.escape(str(r.path))} '
        f'{html.escape(str(r.sha256)[:12])}</span></td><td class="l">{_text(r.case_name)}</td>'
        f'<td class="{result.lower().replace(" ", "-")}">{result}</td><td>{_text(r.expected)}</td><td>{exp_text}</td>'
        f"<td>{_num(r.max_abs_deviation_deg)}</td><td>{_num(r.mean_deviation_deg)}</td>"
        f"<td>{_num(r.std_deviation_deg)}</td><td>{_num(r.settling_time_s, 1)}</td>"
        f"<td>{_frac(r.within_5deg_share)}</td><td>{_num(r.alpha3_initial_deg, 1)}</td>"
        f"<td>{_num(r.lateral_max_abs_m)}</td><td>{_frac(r.saturation_share)}</td>"
        f'<td class="l">{html.escape(why)}</td>'
        "</tr>"
    )


_HEAD = (
    '<colgroup><col class="run"><col><col class="res"><col><col><col><col><col><col><col><col><col><col>'
    '<col class="why"></colgroup>'
    "<tr><th>run (file, sha256)</th><th>case</th><th>result</th><th>expected</th><th>as expected</th>"
    "<th>max |e| (&deg;)</th><th>mean e (&deg;)</th><th>std e (&deg;)</th><th>settling (s)</th>"
    "<th>within 5&deg;</th><th>initial &alpha;3 (&deg;)</th><th>max |lateral| (m)</th>"
    "<th>saturated</th><th>why</th></tr>"
)


def html_report(runs: pd.DataFrame, title: str, notes: Sequence[str] = ()) -> str:
    """A self-contained HTML page (inline CSS, no script, no external file)."""
    records = list(runs.itertuples())
    results = [verdict(r.status, r.passed) for r in records]
    rows = "".join(_row_html(r, result) for r, result in zip(records, results))
    counts = {v: results.count(v) for v in (PASS, FAIL, NOT_EVALUATED, ERROR)}
    note_html = "".join(f'<p class="note">{html.escape(n)}</p>' for n in notes)
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
        f"<h1>{html.escape(title)}</h1>"
        f"<p>{len(runs)} runs: <b>{counts[PASS]} passed</b>, {counts[FAIL]} failed, "
        f"{counts[NOT_EVALUATED]} not evaluated, {counts[ERROR]} could not be scored.</p>"
        f"{note_html}<table>{_HEAD}{rows}</table>"
        '<p class="note">e = heading deviation from the target active at each instant; max / mean / std '
        "(population) over the evaluation window, as in Table 6 of the paper (JMSE 2023, 11(4), 740); "
        "settling = first time from which |e| stays within 5&deg;. NOT EVALUATED: no reading with a heading "
        "controller engaged, or a window too short to judge (the reason says which); never a pass.</p></body></html>\n"
    )


def write_html(
    runs: pd.DataFrame, path: str | Path, title: str, notes: Sequence[str] = (), *, overwrite: bool = False
) -> Path:
    """Write the HTML scoreboard (see ``html_report``)."""
    return write_atomic(path, html_report(runs, title, notes), overwrite=overwrite)


def junit_report(runs: pd.DataFrame, suite: str) -> str:
    """One JUnit testsuite, one testcase per run: FAIL a failure, ERROR an error, NOT EVALUATED a
    skipped testcase (CI shows it as neither passed nor failed), each with its reason as the message."""
    from xml.etree import ElementTree as ET

    records = list(runs.itertuples())
    results = [verdict(r.status, r.passed) for r in records]
    counts = {v: results.count(v) for v in (FAIL, NOT_EVALUATED, ERROR)}
    root = ET.Element("testsuites", name=suite, tests=str(len(records)))
    ts = ET.SubElement(root, "testsuite", name=suite, tests=str(len(records)))
    for el in (root, ts):
        el.set("failures", str(counts[FAIL]))
        el.set("errors", str(counts[ERROR]))
        el.set("skipped", str(counts[NOT_EVALUATED]))
    for r, result in zip(records, results):
        tc = ET.SubElement(ts, "testcase", name=str(r.run_key), classname="uuvlab.score")
        why = reason_text(r.status, r.error, getattr(r, "failures", None), getattr(r, "not_evaluated_reason", None))
        kind = {FAIL: "failure", ERROR: "error", NOT_EVALUATED: "skipped"}.get(result)
        if kind is not None:
            el = ET.SubElement(tc, kind, message=why or str(result), type=str(result))
            el.text = why
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_junit(runs: pd.DataFrame, path: str | Path, suite: str, *, overwrite: bool = False) -> Path:
    """Write the JUnit report (see ``junit_report``)."""
    return write_atomic(path, junit_report(runs, suite), overwrite=overwrite)
