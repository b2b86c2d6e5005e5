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
from .verdict import ERROR, FAIL, PASS, as_expected, verdict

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


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2em;color:#222}
h1{font-size:1.4em}table{border-collapse:collapse;font-size:.9em}
th,td{border:1px solid #ccc;padding:.3em .6em;text-align:right}th{background:#f0f0f0}
td.l{text-align:left}.pass{background:#d9f2d9;font-weight:bold}.fail{background:#f8d0d0;font-weight:bold}
.error{background:#fde9c8;font-weight:bold}.note{color:#666;font-size:.85em}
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
    why = r.error if r.status != "ok" else (r.failures if isinstance(r.failures, str) else "")
    why = "" if why in (None, "[]") or (isinstance(why, float) and pd.isna(why)) else why
    return (
        "<tr>"
        f'<td class="l">{html.escape(str(r.run_key))}</td><td class="l">{_text(r.case_name)}</td>'
        f'<td class="{result.lower()}">{result}</td><td>{_text(r.expected)}</td><td>{exp_text}</td>'
        f"<td>{_num(r.max_abs_deviation_deg)}</td><td>{_num(r.mean_deviation_deg)}</td>"
        f"<td>{_num(r.std_deviation_deg)}</td><td>{_num(r.settling_time_s, 1)}</td>"
        f"<td>{_frac(r.within_5deg_share)}</td><td>{_num(r.alpha3_initial_deg, 1)}</td>"
        f"<td>{_num(r.lateral_max_abs_m)}</td><td>{_frac(r.saturation_share)}</td>"
        f'<td class="l">{html.escape(str(r.path))}<br><span class="note">{html.escape(str(r.sha256)[:12])}</span></td>'
        f'<td class="l">{html.escape(str(why))}</td>'
        "</tr>"
    )


_HEAD = (
    "<tr><th>run</th><th>case</th><th>result</th><th>expected</th><th>as expected</th>"
    "<th>max |e| (&deg;)</th><th>mean e (&deg;)</th><th>std e (&deg;)</th><th>settling (s)</th>"
    "<th>within 5&deg;</th><th>initial &alpha;3 (&deg;)</th><th>max |lateral| (m)</th>"
    "<th>saturated</th><th>file</th><th>why</th></tr>"
)


def html_report(runs: pd.DataFrame, title: str, notes: Sequence[str] = ()) -> str:
    """A self-contained HTML page (inline CSS, no script, no external file)."""
    records = list(runs.itertuples())
    results = [verdict(r.status, r.passed) for r in records]
    rows = "".join(_row_html(r, result) for r, result in zip(records, results))
    counts = {v: results.count(v) for v in (PASS, FAIL, ERROR)}
    note_html = "".join(f'<p class="note">{html.escape(n)}</p>' for n in notes)
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
        f"<h1>{html.escape(title)}</h1>"
        f"<p>{len(runs)} runs: <b>{counts[PASS]} passed</b>, {counts[FAIL]} failed, "
        f"{counts[ERROR]} could not be scored.</p>"
        f"{note_html}<table>{_HEAD}{rows}</table>"
        '<p class="note">e = heading deviation from the target active at each instant; max / mean / std '
        "(population) over the evaluation window, as in Table 6 of the paper (JMSE 2023, 11(4), 740); "
        "settling = first time from which |e| stays within 5&deg;.</p></body></html>\n"
    )


def write_html(
    runs: pd.DataFrame, path: str | Path, title: str, notes: Sequence[str] = (), *, overwrite: bool = False
) -> Path:
    """Write the HTML scoreboard (see ``html_report``)."""
    return write_atomic(path, html_report(runs, title, notes), overwrite=overwrite)
