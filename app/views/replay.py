"""Replay page: recorded vs re-run commands, residuals, verdict, configs, what-if."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import appkit
import pandas as pd
import streamlit as st

from uuvlab.metrics.openloop import open_loop_table6
from uuvlab.plots import replay as rfigs

if TYPE_CHECKING:
    from uuvlab.logs.model import MissionLog
    from uuvlab.onboard import ControllerConfig
    from uuvlab.replay.result import ReplayResult
    from uuvlab.workspace import LogEntry

#: what-if keys: (label, config key, kind)
WHATIF = (
    ("PID kp", "pid.kp", "float"),
    ("PID ki", "pid.ki", "float"),
    ("PID kd", "pid.kd", "float"),
    ("planning distance p (m)", "planner.planning_distance_m", "float"),
    ("tunnel half-width R (m)", "planner.tunnel_half_width_m", "float"),
    ("planner rule", "planner.rule", ("geometric", "paper")),
    ("offset source", "planner.offset_source", ("both", "right", "left")),
    ("allocator mode", "allocator.mode", ("paper", "exact")),
)


def _get(cfg: dict[str, Any], key: str) -> Any:
    a, b = key.split(".")
    return cfg[a][b]


def whatif_ui(base: ControllerConfig, sha: str) -> dict[str, Any] | None:
    """The what-if form; returns the overrides the user applied (None: plain replay)."""
    state_key = f"whatif_{sha}"
    cfg = base.to_dict()
    with st.form(f"whatif_form_{sha}"):
        st.markdown("**What if**: change the controller and re-run it on the recorded inputs")
        cols = st.columns(4)
        values: dict[str, Any] = {}
        for i, (label, key, kind) in enumerate(WHATIF):
            cur = _get(cfg, key)
            col = cols[i % 4]
            if kind == "float":
                values[key] = col.number_input(
                    label, value=float(cur), min_value=0.0, step=0.05, format="%.3f", key=f"wi_{key}_{sha}"
                )
            else:
                values[key] = col.selectbox(label, kind, index=list(kind).index(cur), key=f"wi_{key}_{sha}")
        go = st.form_submit_button("Re-run with these settings")
    if go:
        st.session_state[state_key] = {k: v for k, v in values.items() if v != _get(cfg, k)}
    if st.session_state.get(state_key) and st.button("Back to the recorded config", key=f"wi_reset_{sha}"):
        st.session_state[state_key] = {}
        st.rerun()
    return st.session_state.get(state_key) or None


def verdict_banner(result: ReplayResult, what: str) -> None:
    """The verdict and where the re-run first left the recorded outputs."""
    text = f"**{result.verdict}**: {what} ({result.events} input events, order: {result.order})"
    if result.verdict == "IDENTICAL":
        st.success(text)
    elif result.verdict == "WITHIN_TOLERANCE":
        st.info(text)
    elif result.verdict == "NOTHING_TO_COMPARE":
        st.warning(text + ": the log has no recorded outputs; only the re-run is shown")
    else:
        st.error(text)
    d = result.first_divergence
    if d is not None:
        st.markdown(
            f"First divergence at **t = {d.t_s:.3f} s** in `{d.table}.{d.signal}`: recorded "
            f"`{d.recorded}`, re-run `{d.rerun}`; caused by the input {d.input}."
        )


def render(entry: LogEntry) -> None:
    """The whole page for one library log."""
    log = appkit.load_log(entry)
    appkit.note_ui(entry.name, log)
    base = appkit.load_replay(entry)
    overrides = whatif_ui(base.config, entry.sha256)
    result = appkit.load_replay(entry, overrides) if overrides else base
    what = (
        ("re-run with " + ", ".join(f"{k} = {v}" for k, v in overrides.items()))
        if overrides
        else f"re-run with the {base.config_source} config vs the recorded commands"
    )
    verdict_banner(result, what)
    c1, c2 = st.columns([3, 2])
    with c1:
        signals_ui(result)
    with c2:
        configs_ui(result)
    if overrides:
        open_loop_ui(log, result, entry)
    overlays_ui(log, result, entry)


def signals_ui(result: ReplayResult) -> None:
    """Per signal: identical / matched, largest and RMS difference, first divergence."""
    st.markdown("**Per signal** (re-run vs recorded)")
    per = result.to_pandas()
    per["identical"] = [f"{i} / {m}" for i, m in zip(per["identical"], per["matched"])]
    st.dataframe(
        per[["signal", "identical", "max_abs_diff", "rms_diff", "first_divergence_t_s"]],
        hide_index=True,
        width="stretch",
        height=260,
        column_config={"identical": "identical / matched", "first_divergence_t_s": "first divergence (s)"},
    )


def configs_ui(result: ReplayResult) -> None:
    """The recorded controller config beside the one the re-run used, changed keys shaded."""
    st.markdown("**Recorded config beside the one used**")
    rec = result.recorded_config.to_dict() if result.recorded_config is not None else None
    table = rfigs.config_table(rec, result.config.to_dict())
    st.dataframe(
        table.style.apply(lambda r: ["background-color: #fde9c8" if r["changed"] else ""] * len(r), axis=1),
        hide_index=True,
        width="stretch",
        height=260,
    )


def open_loop_ui(log: MissionLog, result: ReplayResult, entry: LogEntry) -> None:
    """Table 6 of the what-if commands, scored open-loop beside the recorded ones."""
    st.markdown(
        "**Table 6 the commands would have given, open-loop** (the vehicle's heading cannot change in "
        "a replay; the commanded heading is scored as if the vehicle had tracked it)"
    )
    t6 = open_loop_table6(log, result, appkit.default_settings(entry.path))
    st.dataframe(
        t6.rename(
            columns={
                "max_abs_deviation_deg": "max |e| (deg)",
                "mean_deviation_deg": "mean e (deg)",
                "std_deviation_deg": "std e (deg)",
            }
        ),
        hide_index=True,
        width="stretch",
    )


def overlays_ui(log: MissionLog, result: ReplayResult, entry: LogEntry) -> None:
    """Recorded vs re-run plots of the chosen signals over a time range."""
    t0, t1 = appkit.time_range_ui(log.meta.duration_s, key=f"replay_range_{entry.sha256}")
    chosen = st.multiselect(
        "Signals", rfigs.PLOTTABLE, default=list(rfigs.DEFAULT_SIGNALS), key=f"replay_signals_{entry.sha256}"
    )
    first = result.first_divergence.t_s if result.first_divergence is not None else None
    for name in chosen:
        table = name.split(".", 1)[0]
        st.plotly_chart(
            rfigs.overlay_figure(result.aligned.get(table, pd.DataFrame()), name, first, t0, t1), key=f"overlay_{name}"
        )


st.title("Replay")
entry = appkit.selected_entry()
if entry is None:
    st.info("Pick a log in the sidebar, or upload one on the Logs page.")
else:
    st.caption(
        f"{entry.name}: the recorded sonar and compass streams through the same onboard planner, "
        "PID and allocator, compared output by output."
    )
    with appkit.guard(f"{entry.name} cannot be replayed"):  # any error: one line, never a traceback
        render(entry)
