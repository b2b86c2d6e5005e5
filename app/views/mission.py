"""Mission page: the deviation dashboard of one run (Table 6 card, Figs. 4, 12, 15, 16, 17)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import appkit
import streamlit as st
from views.report_button import report_download

from uuvlab.campaign.verdict import verdict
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


def table6_card(score: RunScore) -> None:
    """max / mean / std of the deviation over the window, the window and pass/fail."""
    f = score.figures
    with st.container(border=True, key="table6"):
        st.markdown("#### Table 6: heading deviation over the evaluation window")
        c = st.columns([1, 1, 1, 1.2])
        c[0].metric("max |e| (deg)", appkit.fmt3(f["max_abs_deviation_deg"]))
        c[1].metric("mean e (deg)", appkit.fmt3(f["mean_deviation_deg"]))
        c[2].metric("std e (deg)", appkit.fmt3(f["std_deviation_deg"]))
        c[3].metric("result", verdict("ok", score.passed))  # a RunScore is a run scored "ok"
        if f["window_start_s"] is None:
            win = "empty (the heading never came within the band)"
        else:
            win = f"{f['window_start_s']:.2f} s .. {f['window_end_s']:.2f} s, {f['window_samples']} compass readings"
        st.caption(
            f"Window: {score.settings.window.describe()}: {win}. "
            f"Settling time {_settling(f['settling_time_s'])}; "
            f"pass rule: {_thresholds(score.settings.thresholds)}. Paper (pool, Cases I-III): "
            "max 5.925 / 4.428 / 4.583, mean 1.049 / 1.688 / -1.081, std 1.829 / 1.512 / 1.249 deg."
        )
        if score.failures:
            st.error("Failed: " + "; ".join(score.failures))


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
    window = window_ui(appkit.default_settings(entry.path).window)
    if log.target.empty and log.plan.empty and log.controller_config() is None and not log.heading.empty:
        # a heading-only log (issue 14, engineer E): one input for a fixed target; without one, the heading alone
        deg = st.number_input("Target heading, deg (the log records none)", 0.0, 360.0, None, key=f"target_{entry.sha256}")
        if deg is None:
            st.info(f"{entry.name}: no target heading in the log: its heading is shown; enter a target to score it.")
            st.line_chart(log.heading, x="t_s", y="heading_deg")
            return
        from dataclasses import replace

        from uuvlab.metrics.score import score_run

        log, settings = log.with_target(((0.0, float(deg)),)), appkit.default_settings(entry.path)
        score = score_run(log, settings=replace(settings, window=window or settings.window))
        st.caption(f"Target heading: {log.target_origin.removeprefix('given: ')} (entered above)")
    else:
        score = appkit.load_score(entry, window)
    table6_card(score)
    report_download(entry, key="mission_report")
    t0, t1 = appkit.time_range_ui(log.meta.duration_s, key=f"mission_range_{entry.sha256}")
    ws0 = score.figures["window_start_s"]
    dev = score.deviation
    from uuvlab.metrics.events import mission_events  # events on every time plot (issue 16), one call
    from uuvlab.plots.events import with_events

    figs = with_events(  # uuvlab.plots.mission, its builders drawing the events
        "uuvlab.plots.mission", mission_events(log, window=(ws0, score.figures["window_end_s"]))
    )
    st.plotly_chart(figs.heading_figure(dev, t0, t1, window_start_s=ws0), key="fig_heading")
    st.plotly_chart(figs.deviation_figure(dev, t0, t1, window_start_s=ws0), key="fig_deviation")
    st.plotly_chart(figs.alpha3_figure(log.plan, t0, t1), key="fig_alpha3")
    st.plotly_chart(figs.ranges_figure(log.ranges, t0, t1), key="fig_ranges")
    st.plotly_chart(figs.lateral_figure(log.plan, log.ground_truth, t0, t1), key="fig_lateral")
    if not log.ground_truth.empty:
        st.plotly_chart(figs.path_figure(log.ground_truth, _half_width(log), t0, t1), key="fig_path")
    else:
        st.caption("No ground truth in this log (not a simulated run): no path in the tunnel.")
    st.plotly_chart(
        figs.thrust_figure(log.control, log.thrusters, t0, t1, max_thrust_n=_max_thrust(log)), key="fig_thrust"
    )


st.title("Mission")
entry = appkit.selected_entry()
if entry is None:
    st.info("Pick a log in the sidebar, or upload one on the Logs page.")
else:
    with appkit.guard(f"{entry.name} cannot be scored"):  # any error: one line, never a traceback
        render(entry)
