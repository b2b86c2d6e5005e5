"""Mission page: the deviation dashboard of one run (Table 6 card, Figs. 4, 12, 15, 16, 17 of the paper)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import appkit
import streamlit as st
from views.report_button import report_download

from uuvlab.campaign.verdict import score_verdict
from uuvlab.metrics.windows import Window

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog
    from uuvlab.metrics.score import RunScore, Thresholds
    from uuvlab.workspace import LogEntry


def window_ui(default: Window) -> Window | None:
    """The evaluation window: the one ``uuvlab score`` uses, or another rule. None = the default."""

    choice = st.selectbox(
        "Evaluation window",
        [
            "as `uuvlab score` (" + default.describe() + ")",
            "from first arrival within 2 deg",
            "whole run",
            "from a time",
        ],
        key="mission_window",
    )
    if choice.startswith("as "):
        return None
    if choice == "whole run":
        return Window.whole()
    if choice == "from a time":
        return Window.from_time(st.number_input("window start (s)", 0.0, value=20.0, step=1.0, key="mission_from"))
    return Window.arrival()


#: the paper's own Table 6, shown only beside uuvlab's own (paper / pool) runs
PAPER_TABLE6 = (
    " Paper (pool, Cases I-III): max 5.925 / 4.428 / 4.583, mean 1.049 / 1.688 / -1.081, std 1.829 / 1.512 / 1.249 deg."
)


def table6_card(score: RunScore, paper: bool = True) -> None:
    """max / mean / std of the deviation over the window, the window and pass/fail."""
    f = score.figures
    with st.container(border=True, key="table6"):
        st.markdown("#### Table 6: heading deviation over the evaluation window")
        c = st.columns([1, 1, 1, 1.2])
        c[0].metric("max |e| (deg)", appkit.fmt3(f["max_abs_deviation_deg"]))
        c[1].metric("mean e (deg)", appkit.fmt3(f["mean_deviation_deg"]))
        c[2].metric("std e (deg)", appkit.fmt3(f["std_deviation_deg"]))
        c[3].metric("result", score_verdict(score))  # PASS, FAIL or NOT EVALUATED
        if f["window_start_s"] is None:
            win = "empty (the heading never came within the band)"
        else:
            win = f"{f['window_start_s']:.2f} s .. {f['window_end_s']:.2f} s, {f['window_samples']} compass readings"
        st.caption(
            f"Window: {score.settings.window.describe()}: {win}. "
            f"Settling time {_settling(f['settling_time_s'])}; "
            f"pass rule: {_thresholds(score.settings.thresholds)}." + (PAPER_TABLE6 if paper else "")
        )
        if score.failures:
            st.error("Failed: " + "; ".join(score.failures))
        for note in score.evaluation_notes():  # not evaluated, stretches left out, a window chosen for the log
            st.warning(note)


def _settling(value: float | None) -> str:
    """The settling time through the one formatter, or "not settled" when the heading never settled."""
    shown = appkit.fmt3(value)
    return "not settled" if shown == "-" else f"{shown} s"


def _thresholds(t: Thresholds) -> str:
    parts = [f"{k} <= {v:g}" for k, v in t.to_dict().items() if v is not None]
    return ", ".join(parts) or "none"


def _half_width(log: MissionLog) -> float | None:
    cfg = log.controller_config()
    return None if cfg is None else cfg.planner.tunnel_half_width_m


def _max_thrust(log: MissionLog) -> float | None:
    cfg = log.controller_config()
    return None if cfg is None else cfg.allocator.max_thrust_n


def render(entry: LogEntry) -> None:
    """The whole page for one library log."""
    log = appkit.load_log(entry)
    st.caption(f"{entry.name} · {log.meta.format} · {log.meta.duration_s:.1f} s")
    appkit.note_ui(entry.name, log)
    from uuvlab.logs.explain import coverage_note  # data in a corner of the time axis says why (issue 23)

    partial = coverage_note(log)
    if partial is not None:
        st.caption(f"Time axis: {partial}.")
    from views.settings import settings_table  # the log's controller config / ArduPilot parameters (issue 14)

    settings_table(entry, key="mission_settings")
    window = window_ui(appkit.default_settings(entry.path).window)
    if log.target.empty and log.plan.empty and log.controller_config() is None and not log.heading.empty:
        # a heading-only log (issue 14, engineer E): one input for a fixed target; without one, the heading alone
        deg = st.number_input(
            "Target heading, deg (the log records none)", 0.0, 360.0, None, key=f"target_{entry.sha256}"
        )
        if deg is None:
            st.info(f"{entry.name}: no target heading in the log: its heading is shown; enter a target to score it.")
            from uuvlab.plots.mission import heading_only_figure  # the page's look: title, units, palette

            st.plotly_chart(heading_only_figure(log.heading), key="fig_heading_only")
            return
        from dataclasses import replace

        from uuvlab.metrics.score import score_run

        log, settings = log.with_target(((0.0, float(deg)),)), appkit.default_settings(entry.path)
        score = score_run(log, settings=replace(settings, window=window or settings.window))
        st.caption(f"Target heading: {log.target_origin.removeprefix('given: ')} (entered above)")
    else:
        score = appkit.load_score(entry, window)
    table6_card(score, paper=appkit.own_run(log))
    report_download(entry, key="mission_report")
    plots_ui(entry, log, score)


#: the plots below the main figure, one tab each, drawn only when their tab is open
MORE = ("Deviation histogram", "Probe ranges", "Thrusts", "Path in the tunnel")


@st.fragment
def plots_ui(entry: LogEntry, log: MissionLog, score: RunScore) -> None:
    """Every plot of the page under its time-range slider: moving the slider reruns this fragment only.

    The main figure shares one time axis (heading, deviation, alpha3, offset); the others are
    in tabs, drawn only when opened. Rows and tabs the log has no data for are left out, and
    one line says which and why. The paper's figure numbers only beside uuvlab's own runs.
    """
    from uuvlab.plots import timeline

    t0, t1 = appkit.time_range_ui(log.meta.duration_s, key=f"mission_range_{entry.sha256}")
    ws0 = score.figures["window_start_s"]
    dev = score.deviation
    paper = appkit.own_run(log)
    from uuvlab.metrics.events import mission_events  # events on every time plot (issue 16), one call
    from uuvlab.plots.events import with_events

    events = mission_events(log, window=(ws0, score.figures["window_end_s"]), excluded=score.excluded)
    figs = with_events("uuvlab.plots.mission", events)  # uuvlab.plots.mission, its builders drawing the events
    main = with_events("uuvlab.plots.timeline", events).timeline_figure(
        dev, log.plan, log.ground_truth, t0, t1, window_start_s=ws0, paper=paper
    )
    if main is not None:
        st.plotly_chart(main, key="fig_timeline")
    rows = timeline.timeline_rows(dev, log.plan, log.ground_truth)
    draw: dict[str, tuple[bool, Callable[[], Any]]] = {
        MORE[0]: (bool(rows) and bool(dev["in_window"].any()), lambda: figs.histogram_figure(dev, t0, t1)),
        MORE[1]: (figs.has_points(log.ranges, "range_m"), lambda: figs.ranges_figure(log.ranges, t0, t1, paper=paper)),
        MORE[2]: (
            figs.has_points(log.thrusters, "t1_n"),
            lambda: figs.thrust_figure(
                log.control,
                log.thrusters,
                t0,
                t1,
                max_thrust_n=_max_thrust(log),
                paper=paper,
                thrust_unit=log.thrust_unit,
            ),
        ),
        MORE[3]: (
            figs.has_points(log.ground_truth, "lateral_offset_m"),
            lambda: figs.path_figure(log.ground_truth, _half_width(log), t0, t1, paper=paper),
        ),
    }
    shown = [name for name in MORE if draw[name][0]]
    missing = missing_plots(rows, {name: ok for name, (ok, _) in draw.items()}, not log.ground_truth.empty)
    if missing:
        st.caption("Not drawn, the log lacks their data: " + "; ".join(missing) + ".")
    if rows and not draw[MORE[0]][0]:  # an empty histogram would say nothing (a run not evaluated, never arrived)
        st.caption("No deviation histogram: no reading is in the evaluation window.")
    if not shown:
        return
    for tab, name in zip(st.tabs(shown, key=f"mission_tabs_{entry.sha256}", on_change="rerun"), shown):
        if tab.open:
            with tab:
                st.plotly_chart(draw[name][1](), key=f"fig_{name.split()[-1].lower()}")


#: what a missing plot needs, said to the user
_NEEDS = {
    "heading": "heading and deviation (no compass heading with a target)",
    "alpha3": "alpha3 (no planner output: no sonar plans)",
    "offset": "lateral offset (no sonar plans, no ground truth)",
    MORE[0]: "",
    MORE[1]: "probe ranges (no sonar)",
    MORE[2]: "thrusts (no recorded thruster commands)",
    MORE[3]: "path in the tunnel (no ground truth: not a simulated run)",
}


#: the path plot of a log whose ground truth is mapped but has no tunnel to measure the offset from
_NO_OFFSET = "lateral offset (no sonar plans; the mapped ground truth gives none without the tunnel)"
_NO_TUNNEL = "path in the tunnel (ground truth is mapped, but a pose gives no lateral offset without the tunnel)"


def missing_plots(rows: list[str], more: dict[str, bool], has_ground_truth: bool = False) -> list[str]:
    """The plots this log cannot have, each with what it lacks (for one line on the page).

    ``has_ground_truth``: the log's ground truth has rows (a mapped pose), so a missing
    path is for want of a tunnel, not of a simulated run.
    """
    lacks = {**_NEEDS, "offset": _NO_OFFSET, MORE[3]: _NO_TUNNEL} if has_ground_truth else _NEEDS
    out = [lacks[r] for r in ("heading", "alpha3", "offset") if r not in rows]
    return out + [lacks[name] for name, ok in more.items() if not ok and lacks[name]]


st.title("Mission")
entry = appkit.selected_entry()
if entry is None:
    st.info("Pick a log in the sidebar, or upload one on the Logs page.")
else:
    with appkit.guard(f"{entry.name} cannot be scored"):  # any error: one line, never a traceback
        render(entry)
