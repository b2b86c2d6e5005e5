"""The report's sections, each HTML from one run's (or the runs') results.

Every number goes through the one formatter (``uuvlab.metrics.format.fmt_value``);
times are seconds from the log's start. With ``anonymise`` a divergence's raw
input stamps are left out (the input is named by its time from the start only).
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from uuvlab.campaign.verdict import NOT_EVALUATED, score_verdict
from uuvlab.logs.settings import log_settings
from uuvlab.logs.units import thrust_label
from uuvlab.metrics.format import fmt_value
from uuvlab.plots.compare import settings_diff

from .page import esc, table

if TYPE_CHECKING:
    import plotly.graph_objects as go

    from uuvlab.replay.result import ReplayResult

    from .content import RunContent

#: Draws one figure into the page and returns its HTML block.
AddFigure = Callable[["go.Figure"], str]

PAPER_TABLE6 = (
    "Paper (pool, Cases I-III): max 5.925 / 4.428 / 4.583, mean 1.049 / 1.688 / -1.081, std 1.829 / 1.512 / 1.249 deg."
)
_STAMPED = re.compile(r"stamped (\d+) ns")


def from_start(text: str, start_ns: int) -> str:
    """A replay input's description with its raw ``stamped <ns> ns`` as ``at t = <s> s`` from the start."""
    return _STAMPED.sub(lambda m: f"at t = {fmt_value((int(m.group(1)) - start_ns) / 1e9)} s", text)


def _settling(value: Any) -> str:
    shown = fmt_value(value)
    return "not settled" if shown == "-" else f"{shown} s"


def _thresholds(run: RunContent) -> str:
    parts = [f"{k} <= {v:g}" for k, v in run.settings.thresholds.to_dict().items() if v is not None]
    return ", ".join(parts) or "none"


def table6_section(run: RunContent) -> str:
    """Table 6 (max |e|, mean e, std e over the evaluation window), the window and the result."""
    f = run.score.figures
    result = score_verdict(run.score)
    rows = [
        [fmt_value(f["max_abs_deviation_deg"]), fmt_value(f["mean_deviation_deg"]), fmt_value(f["std_deviation_deg"])]
    ]
    if f["window_start_s"] is None:
        win = "empty (the heading never came within the band)"
    else:
        win = (
            f"{fmt_value(f['window_start_s'], 2)} s .. {fmt_value(f['window_end_s'], 2)} s, "
            f"{f['window_samples']} compass readings"
        )
    failed = f"<p class='verdict bad'>Failed: {esc('; '.join(run.score.failures))}</p>" if run.score.failures else ""
    failed += "".join(f"<p class='verdict warn'>{esc(n)}</p>" for n in run.score.evaluation_notes())
    cls = "ok" if run.score.passed else ("warn" if result == NOT_EVALUATED else "bad")
    return (
        "<section id='table6' class='card'><h2>Table 6: heading deviation over the evaluation window</h2>"
        + table(["max |e| (deg)", "mean e (deg)", "std e (deg)"], rows, numeric=(0, 1, 2)).replace(
            "<table>", "<table class='big'>", 1
        )
        + f"<p class='verdict {cls}'>Result: {esc(result)}</p>{failed}"
        + f"<p class='caption'>Window: {esc(run.settings.window.describe())}: {esc(win)}. "
        f"Settling time {esc(_settling(f['settling_time_s']))}; pass rule: {esc(_thresholds(run))}."
        f"{' ' + esc(PAPER_TABLE6) if run.log.controller_config() is not None else ''}</p></section>"
    )


def _signal_rows(replayed: ReplayResult) -> list[list[object]]:
    """Per signal, diverged first by first divergence time, then the others in table order."""
    sigs = sorted(
        replayed.signals,
        key=lambda s: (s.first_divergence is None, s.first_divergence.t_s if s.first_divergence else 0.0),
    )
    return [
        [
            s.name,
            f"{s.identical} / {s.matched}",
            fmt_value(s.max_abs_diff),
            fmt_value(s.rms_diff),
            fmt_value(None if s.first_divergence is None else s.first_divergence.t_s),
        ]
        for s in sigs
    ]


def replay_section(run: RunContent, add_figure: AddFigure, overlay: go.Figure | None, anonymise: bool) -> str:
    """The replay verdict, where the re-run first left the recorded commands, and per-signal figures."""
    r = run.replay
    if r is None:
        return (
            "<section id='replay'><h2>Replay verdict</h2><p class='verdict warn'>"
            f"Not replayed: {esc(run.replay_problem)}</p></section>"
        )
    cls = {"IDENTICAL": "ok", "WITHIN_TOLERANCE": "ok", "NOTHING_TO_COMPARE": "warn"}.get(r.verdict, "bad")
    text = (
        f"{r.verdict}: re-run with the {r.config_source} config vs the recorded commands "
        f"({r.events} input events, order: {r.order})"
    )
    out = [f"<section id='replay'><h2>Replay verdict</h2><p class='verdict {cls}'>{esc(text)}</p>"]
    d = r.first_divergence
    if d is not None:
        start = run.log.meta.start_ns
        out.append(
            f"<p>First divergence at <b>t = {esc(fmt_value(d.t_s))} s</b> from the log's start in "
            f"<code>{esc(d.table)}.{esc(d.signal)}</code>: recorded <code>{esc(d.recorded)}</code>, re-run "
            f"<code>{esc(d.rerun)}</code>; caused by the input {esc(from_start(d.input, start))}.</p>"
        )
        if not anonymise:
            out.append(f"<p class='caption'>Raw stamps: output {d.stamp_ns} ns; input: {esc(d.input)}.</p>")
    header = ["signal", "identical / matched", "max |diff|", "rms diff", "first divergence (s)"]
    opened = " open" if d is not None else ""  # an IDENTICAL replay's 24 rows of zeros stay folded
    out.append(
        f"<details{opened}><summary>Per signal ({len(r.signals)})</summary>"
        f"{table(header, _signal_rows(r), numeric=(2, 3, 4))}</details>"
    )
    if overlay is not None:
        out.append(add_figure(overlay))
    out.append("</section>")
    return "".join(out)


def mission_section(
    figures: Sequence[go.Figure], add_figure: AddFigure, has_ground_truth: bool, has_offset: bool = True
) -> str:
    """The Mission page's plots over the whole log (its events marked: target changes, planner status,
    saturation, gaps, the evaluation window, the first divergence).

    ``has_offset``: the ground truth gives a lateral offset (a simulated tunnel run's does; a
    mapped pose of another simulator does not), without which there is no path to draw.
    """
    if not has_ground_truth:
        note = "<p class='caption'>No ground truth in this log (not a simulated run): no path in the tunnel.</p>"
    elif not has_offset:
        note = (
            "<p class='caption'>Ground truth is mapped, but a pose gives no lateral offset without the tunnel: "
            "no path in the tunnel.</p>"
        )
    else:
        note = ""
    blocks = "".join(add_figure(f) for f in figures)
    return f"<section id='mission'><h2>Mission plots</h2>{note}{blocks}</section>"


def compare_section(runs: Sequence[RunContent], add_figure: AddFigure, overlay: go.Figure) -> str:
    """Table 6 of every run in one table, the settings that differ between them (the Compare view's
    ``settings_diff`` of each log's recorded settings: controller config, or ArduPilot parameters),
    and the Compare view's overlay."""
    header = ["run", "max |e| (deg)", "mean e (deg)", "std e (deg)", "settling (s)", "result", "replay", "duration (s)"]
    rows = []
    for r in runs:
        f = r.score.figures
        rows.append(
            [
                r.name,
                fmt_value(f["max_abs_deviation_deg"]),
                fmt_value(f["mean_deviation_deg"]),
                fmt_value(f["std_deviation_deg"]),
                fmt_value(f["settling_time_s"]),
                score_verdict(r.score),
                r.verdict,
                fmt_value(r.log.meta.duration_s, 1),
            ]
        )
    diff_frame = settings_diff({r.name: log_settings(r.log.meta.path)[0] for r in runs})
    diff = (
        table(list(diff_frame.columns), diff_frame.astype(str).values.tolist())
        if not diff_frame.empty
        else "<p>Every run used the same controller settings.</p>"
    )
    return (
        "<section id='compare'><h2>Runs side by side</h2>"
        + table(header, rows, numeric=(1, 2, 3, 4, 7))
        + f"<h3>Settings that differ</h3>{diff}{add_figure(overlay)}</section>"
    )


def issues_section(runs: Sequence[RunContent]) -> str:
    """The issues found reading each log (gaps, counts, stamps, config), or that there were none."""
    rows = [[r.name, i.code, i.topic or "", i.message] for r in runs for i in r.log.issues]
    body = table(["run", "code", "topic", "message"], rows) if rows else "<p>No issues found reading the logs.</p>"
    return f"<section id='issues'><h2>Log issues</h2>{body}</section>"


def manifest_section(manifest: dict[str, Any]) -> str:
    """The manifest: each run's name, sha256, format and duration, the version and the command."""
    rows = [
        [r["role"], r["name"], r["sha256"], r["format"], fmt_value(r["duration_s"], 1), thrust_label(r["thrust_unit"])]
        for r in manifest["runs"]
    ]
    return (
        "<section id='manifest'><h2>Manifest</h2>"
        f"<p>uuvlab {esc(manifest['uuvlab_version'])}. Made again with: <code>{esc(manifest['command'])}</code></p>"
        + table(["role", "log", "sha256", "format", "duration (s)", "thrusters"], rows)
        + f"<pre>{esc(json.dumps(manifest, indent=1, sort_keys=True, default=str))}</pre></section>"
    )
