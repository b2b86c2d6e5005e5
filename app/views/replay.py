"""Replay page: recorded vs re-run commands, residuals, verdict, configs, what-if."""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Any

import appkit
import pandas as pd
import streamlit as st
from views.report_button import report_download

from uuvlab.metrics.format import fmt_value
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
        values: dict[str, Any] = {}
        for i, (label, key, kind) in enumerate(WHATIF):
            cur = _get(cfg, key)
            if i % 4 == 0:  # a row of columns per four inputs: the tab order follows the reading order
                cols = st.columns(4)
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


def verdict_banner(result: ReplayResult, what: str, start_ns: int) -> None:
    """The verdict and where the re-run first left the recorded outputs (times from the log's start)."""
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
            f"First divergence at **t = {fmt_value(d.t_s)} s** from the log's start in `{d.table}.{d.signal}`: "
            f"recorded `{_shown(d.recorded)}`, re-run `{_shown(d.rerun)}`; caused by the input "
            f"{_input_from_start(d.input, start_ns)}."
        )
        st.caption(f"Raw stamps: output {d.stamp_ns} ns; input: {d.input}.")


_STAMPED = re.compile(r"stamped (\d+) ns")


def _input_from_start(text: str, start_ns: int) -> str:
    """An input's description with its raw ``stamped <ns> ns`` as ``at t = <s> s`` from the log's start."""
    return _STAMPED.sub(lambda m: f"at t = {fmt_value((int(m.group(1)) - start_ns) / 1e9)} s", text)


def _shown(value: object) -> str:
    """A recorded / re-run value: numbers through the one formatter, the rest as they are."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return str(value)
    return fmt_value(value)


def gains_only(overrides: dict[str, Any] | None) -> bool:
    """True when a what-if changed only PID gains (``pid.*`` keys)."""
    return bool(overrides) and all(k.startswith("pid.") for k in overrides or {})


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
    verdict_banner(result, what, log.meta.start_ns)
    report_download(entry, key="replay_report")
    # tabs, not two columns: each table gets the page's width (at 800 px two columns cut both)
    per_signal, configs = st.tabs(["Per signal", "Config: recorded beside used"])
    with per_signal:
        signals_ui(result)
    with configs:
        configs_ui(result)
    if overrides:
        from views.resim_panel import render_resim  # the closed-loop what-if (issue 13) replaces the open-loop rows

        render_resim(entry, overrides)
    overlays_ui(log, result, entry)


def signal_order(per: pd.DataFrame) -> pd.DataFrame:
    """Diverged signals first, by first divergence time (ties in table order), then the unchanged ones."""
    diverged = per["first_divergence_t_s"].notna()
    first = per[diverged].sort_values("first_divergence_t_s", kind="stable")
    return pd.concat([first, per[~diverged]]).reset_index(drop=True)


def _fmt_columns(df: pd.DataFrame, columns: list[str]) -> Any:
    """``df`` styled with the one formatter (``fmt_value``, 3 decimals, '-' for none) on ``columns``."""
    return df.style.format(fmt_value, subset=pd.Index(columns))


def signals_ui(result: ReplayResult) -> None:
    """Per signal: identical / matched, largest and RMS difference, first divergence; diverged first."""
    st.markdown("**Per signal** (re-run vs recorded; diverged signals first)")
    per = signal_order(result.to_pandas())
    per["identical"] = [f"{i} / {m}" for i, m in zip(per["identical"], per["matched"])]
    shown = per[["signal", "identical", "max_abs_diff", "rms_diff", "first_divergence_t_s"]]
    st.dataframe(
        _fmt_columns(shown, ["max_abs_diff", "rms_diff", "first_divergence_t_s"]),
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
        column_config=CONFIG_COLUMNS,
    )


#: widths that fit the config table's four columns in the page's narrower column
CONFIG_COLUMNS = {
    "key": st.column_config.TextColumn("key", width="medium"),
    "recorded": st.column_config.TextColumn("recorded", width="small"),
    "used": st.column_config.TextColumn("used", width="small"),
    "changed": st.column_config.CheckboxColumn("changed", width="small"),
}


def open_loop_ui(log: MissionLog, result: ReplayResult, entry: LogEntry) -> None:
    """Table 6 of the what-if commands, scored open-loop beside the recorded ones."""
    st.markdown(
        "**Table 6 the commands would have given, open-loop** (the vehicle's heading cannot change in "
        "a replay; the commanded heading is scored as if the vehicle had tracked it)"
    )
    t6 = open_loop_table6(log, result, appkit.default_settings(entry.path))
    t6 = t6.rename(
        columns={
            "max_abs_deviation_deg": "max |e| (deg)",
            "mean_deviation_deg": "mean e (deg)",
            "std_deviation_deg": "std e (deg)",
        }
    )
    numeric = [c for c in t6.columns if pd.api.types.is_float_dtype(t6[c])]
    st.dataframe(_fmt_columns(t6, numeric), hide_index=True, width="stretch")


@st.fragment
def overlays_ui(log: MissionLog, result: ReplayResult, entry: LogEntry) -> None:
    """Recorded vs re-run of the chosen signals over a time range, in one figure on one time axis.

    A fragment: moving the slider or choosing signals reruns these plots only, not the replay.
    """
    t0, t1 = appkit.time_range_ui(log.meta.duration_s, key=f"replay_range_{entry.sha256}")
    d = result.first_divergence
    diverged = [f"{d.table}.{d.signal}"] if d is not None and f"{d.table}.{d.signal}" in rfigs.PLOTTABLE else []
    chosen = st.multiselect(  # the signal that diverged first, then the planner's and the controller's output
        "Signals",
        rfigs.PLOTTABLE,
        default=list(dict.fromkeys(diverged + list(rfigs.DEFAULT_SIGNALS))),
        key=f"replay_signals_{entry.sha256}",
    )
    first = d.t_s if d is not None else None
    from uuvlab.metrics.events import mission_events  # events on every time plot (issue 16), one call
    from uuvlab.plots.events import with_events

    efigs = with_events(rfigs, mission_events(log, divergence=result.first_divergence))
    aligned = {name: result.aligned.get(name.split(".", 1)[0], pd.DataFrame()) for name in chosen}
    empty = [name for name, frame in aligned.items() if frame.empty]
    if empty:
        st.caption("Not drawn, neither recorded nor re-run in this log: " + ", ".join(empty) + ".")
    drawn = {name: frame for name, frame in aligned.items() if not frame.empty}
    if drawn:
        st.plotly_chart(efigs.overlays_figure(drawn, first, t0, t1), key="overlays")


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
