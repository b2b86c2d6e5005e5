"""Compare runs page: several runs overlaid on one aligned axis, Table 6 of each, the settings that differ,
their log issues and their mission events."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

import appkit
import numpy as np
import pandas as pd
import streamlit as st
from views.report_button import report_download

from uuvlab.campaign.verdict import score_verdict
from uuvlab.metrics.align import MODES, Alignment, RunAxis, align_run
from uuvlab.metrics.events import KINDS, EventSet, mission_events
from uuvlab.plots import compare as cfigs
from uuvlab.plots.events import SHOWN_KINDS, STYLES

if TYPE_CHECKING:
    from uuvlab.campaign.store import ResultStore
    from uuvlab.workspace import LogEntry

MODE_LABELS = {
    "time": "log time from start",
    "arrival": "time since arrival in the band",
    "station": "distance along the tunnel (station)",
    "event": "a mission event",
}
#: Event kinds not drawn until asked for: several runs' evaluation windows overlap into one shade.
_OFF_AT_FIRST = ("window",)
EVENT_LABELS = {k: STYLES[k].legend for k in KINDS if k != "divergence"}  # divergence needs a replay: Replay page


# --- cached loaders around library calls ------------------------------------------


def _entry(sha: str) -> LogEntry:
    return appkit.workspace().get(sha)


@st.cache_data(show_spinner=False, max_entries=64)
def load_events(sha: str) -> EventSet:
    """The mission events of a library log, with its evaluation window (as ``uuvlab score`` takes it)."""
    entry = _entry(sha)
    score = appkit.load_score(entry)
    f = score.figures
    window = (f["window_start_s"], f["window_end_s"])
    return mission_events(appkit.load_log(entry), window=window, excluded=score.excluded)


@st.cache_data(show_spinner=False, max_entries=64)
def load_axis(sha: str, alignment_json: str) -> RunAxis:
    """The aligned axis of a library log."""
    alignment = Alignment(**json.loads(alignment_json))
    return align_run(appkit.load_log(_entry(sha)), alignment, load_events(sha))


@st.cache_data(show_spinner=False, max_entries=64)
def load_settings(sha: str) -> dict[str, Any]:
    """A library log's settings (``uuvlab.logs.settings.log_settings``: recorded config or ArduPilot parameters)."""
    from uuvlab.logs.settings import log_settings

    return dict(log_settings(_entry(sha).path)[0])


# --- the page's parts ------------------------------------------------------------


def _store() -> ResultStore:
    from uuvlab.campaign.store import ResultStore

    return ResultStore(appkit.workspace().db_path)


def library_ui() -> list[LogEntry]:
    """Runs picked from the library (every dataset and upload)."""
    entries = appkit.workspace().entries()
    labels = appkit.picker_labels(entries)
    by_sha = {e.sha256: e for e in entries}
    sel = appkit.selected_entry()
    picked = st.multiselect(
        "Runs",
        list(by_sha),
        default=[sel.sha256] if sel is not None and sel.sha256 in by_sha else [],
        format_func=lambda s: labels[s],
        key="cmp_runs",
        help="Two or more runs of the library (datasets and uploads).",
    )
    return [by_sha[s] for s in picked]


def campaign_ui() -> list[LogEntry]:
    """Runs picked from a campaign of the results database (their logs join the library by reference)."""
    from uuvlab.campaign.store import latest_per_run

    with _store() as store:
        known = store.campaigns()
        if not known:
            st.info("The database holds no campaign yet: score some folders on the Campaign page.")
            return []
        name = st.selectbox("Campaign", known, key="cmp_campaign")
        runs = latest_per_run(store.runs(name))
    paths = dict(zip(runs["run_key"].astype(str), runs["path"].astype(str)))
    keys = st.multiselect("Runs of the campaign", sorted(paths), key="cmp_campaign_runs")
    ws = appkit.workspace()
    out = []
    for key in keys:
        with appkit.guard(f"{key} cannot be compared"):
            out.append(ws.find_path(paths[key]) or ws.register(paths[key]))
    return out


def _event_label(kind: str) -> str:
    return EVENT_LABELS[kind]


def alignment_ui() -> Alignment:
    """How the runs are aligned: the mode, and its band or event."""
    cols = st.columns([2, 1, 1])
    mode = cols[0].radio(
        "Align by", MODES, format_func=lambda m: MODE_LABELS[m], horizontal=True, key="cmp_align", index=0
    )
    if mode == "arrival":
        band = cols[1].number_input("band (deg)", min_value=0.1, value=2.0, step=0.5, key="cmp_band")
        return Alignment("arrival", band_deg=float(band))
    if mode == "event":
        kinds: list[str] = list(EVENT_LABELS)
        kind = cols[1].selectbox("event", kinds, format_func=_event_label, key="cmp_event")
        nth = cols[2].number_input("which one (1 = first)", min_value=1, value=1, step=1, key="cmp_event_n")
        return Alignment("event", event_kind=str(kind or "target"), event_index=int(nth) - 1)
    return Alignment(mode)


def table6(entries: list[LogEntry], names: dict[str, str], axes: dict[str, RunAxis]) -> pd.DataFrame:
    """Table 6 of each run (as ``uuvlab score`` gives it) and where its aligned x starts."""
    rows = []
    for e in entries:
        s = appkit.load_score(e)
        f = s.figures
        axis = axes.get(e.sha256)
        rows.append(
            {
                "run": names[e.sha256],
                "max |e| (deg)": appkit.fmt3(f["max_abs_deviation_deg"]),
                "mean e (deg)": appkit.fmt3(f["mean_deviation_deg"]),
                "std e (deg)": appkit.fmt3(f["std_deviation_deg"]),
                "result": score_verdict(s),
                "window": s.settings.window.describe(),
                "settling time (s)": appkit.fmt3(f["settling_time_s"]),
                "aligned at (s)": "-" if axis is None or axis.origin_s is None else appkit.fmt3(axis.origin_s),
            }
        )
    return pd.DataFrame(rows)


def issues_table(entries: list[LogEntry], names: dict[str, str]) -> pd.DataFrame:
    """Every log issue of every run, one row each."""
    rows = [{"run": names[e.sha256], **r} for e in entries for r in appkit.issue_rows(appkit.load_log(e))]
    return pd.DataFrame(rows, columns=["run", "code", "topic", "message"])


def events_table(entries: list[LogEntry], names: dict[str, str]) -> pd.DataFrame:
    """Every mission event of every run (times from each log's start)."""
    frames = [load_events(e.sha256).to_pandas().assign(run=names[e.sha256]) for e in entries]
    frames = [f for f in frames if not f.empty]
    if not frames:
        return pd.DataFrame(columns=["run", "kind", "label", "start_s", "end_s", "detail"])
    return pd.concat(frames, ignore_index=True)[["run", "kind", "label", "start_s", "end_s", "detail"]]


def _run(e: LogEntry, name: str, axis: RunAxis) -> cfigs.CompareRun:
    log = appkit.load_log(e)
    dev = appkit.load_score(e).deviation
    events = load_events(e.sha256)
    return cfigs.CompareRun(name, axis, dev, log.plan, log.ground_truth, log.thrusters, events, log.thrust_unit)


def figure_ui(entries: list[LogEntry], names: dict[str, str], alignment: Alignment, axes: dict[str, RunAxis]) -> None:
    """The overlay of the runs that could be aligned, with its options; a line for each run that could not."""
    for e in entries:
        axis = axes[e.sha256]
        if not axis.ok:
            st.warning(f"{names[e.sha256]} is not drawn: {axis.reason}.")
    cols = st.columns([1, 3])
    thrust = cols[0].selectbox("Thrust panel", cfigs.THRUST_CHOICES, key="cmp_thrust")
    kinds = cols[1].multiselect(
        "Events on the plot (click a legend entry to hide or show it)",
        list(EVENT_LABELS),
        default=[k for k in SHOWN_KINDS if k in EVENT_LABELS and k not in _OFF_AT_FIRST],
        format_func=_event_label,
        key="cmp_kinds",
    )
    runs = [_run(e, names[e.sha256], axes[e.sha256]) for e in entries]
    x_range = range_ui(runs, alignment)
    fig = cfigs.compare_figure(
        runs, alignment, x_range=x_range, thrust=thrust, event_kinds=kinds, band_deg=alignment.band_deg
    )
    st.plotly_chart(fig, key="fig_compare")


def range_ui(runs: list[cfigs.CompareRun], alignment: Alignment) -> tuple[float, float] | None:
    """A range slider over the aligned axis (the traces are cut to it and downsampled again, as on Mission)."""
    extent = cfigs.x_extent(runs)
    if extent is None or extent[1] - extent[0] <= 0:
        return None
    lo, hi = float(np.floor(extent[0])), float(np.ceil(extent[1]))
    step = 0.1 if hi - lo <= 600 else 1.0
    unit = alignment.x_title.rsplit("(", 1)[-1].rstrip(")")
    got = st.slider(f"Range ({unit}): the plot follows", lo, hi, (lo, hi), step=step, key=f"cmp_range_{alignment.mode}")
    return None if got == (lo, hi) else (float(got[0]), float(got[1]))


def render(entries: list[LogEntry]) -> None:
    """Everything below the run picker, for two or more runs."""
    labels = appkit.picker_labels(appkit.workspace().entries())
    names = {e.sha256: labels.get(e.sha256, e.name) for e in entries}
    good: list[LogEntry] = []
    for e in entries:  # a run that cannot be read or scored is one line; the others are compared
        with appkit.guard(f"{names[e.sha256]} cannot be compared"):
            appkit.load_score(e)
            good.append(e)
    alignment = alignment_ui()
    aj = json.dumps(alignment.to_dict(), sort_keys=True)
    axes = {e.sha256: load_axis(e.sha256, aj) for e in good}
    with appkit.guard("The overlay cannot be drawn"):
        figure_ui(good, names, alignment, axes)
    if good:  # the first run's shareable report, the others beside it (H2's button; built only when clicked)
        report_download(good[0], key="compare_report", compare=good[1:])
    st.subheader("Table 6 of each run")
    st.dataframe(table6(good, names, axes), hide_index=True, key="cmp_table6")
    st.subheader("Settings that differ")
    diff = cfigs.settings_diff({names[e.sha256]: load_settings(e.sha256) for e in good})
    if diff.empty:
        st.caption("Every run records the same controller settings.")
    else:
        st.dataframe(diff, hide_index=True, key="cmp_diff")
    st.subheader("Log issues")
    issues = issues_table(good, names)
    if issues.empty:
        st.caption("No run has a log issue.")
    else:
        st.dataframe(issues, hide_index=True, key="cmp_issues")
    with st.expander("Mission events of each run (times from each log's start)"):
        st.dataframe(events_table(good, names), hide_index=True, key="cmp_events")


st.title("Compare runs")
source = st.radio("Runs from", ["The library", "A campaign in the database"], horizontal=True, key="cmp_source")
with appkit.guard("Runs"):
    picked = library_ui() if source == "The library" else campaign_ui()
    if len(picked) < 2:
        st.info("Pick two or more runs to compare them.")
    else:
        render(picked)
