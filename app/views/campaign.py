"""Campaign page: score folders (or pick a scored campaign), scoreboard, distributions, comparison, export."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import appkit
import pandas as pd
import streamlit as st
from views.campaign_db import database_ui, db_path
from views.report_button import report_download

from uuvlab.campaign.compare import split_key
from uuvlab.campaign.store import latest_per_run
from uuvlab.campaign.verdict import ERROR, FAIL, NOT_EVALUATED, PASS, RESULTS, reason_text, verdict
from uuvlab.metrics.windows import Window, window_lines
from uuvlab.plots.campaign import distributions_figure

if TYPE_CHECKING:
    from uuvlab.campaign.store import ResultStore

BOARD_COLUMNS = [
    "campaign",
    "run_key",
    "case_name",
    "result",
    "expected",
    "window",
    "max_abs_deviation_deg",
    "mean_deviation_deg",
    "std_deviation_deg",
    "settling_time_s",
    "log_format",
    "path",
    "why",
]
SHOWN_COLUMNS = [c for c in BOARD_COLUMNS if c != "path"] + ["file", "digest"]

RESULT_COLOURS = {
    PASS: "background-color: #d9f2d9",
    FAIL: "background-color: #f8d0d0",
    NOT_EVALUATED: "background-color: #e4e4f4",
    ERROR: "background-color: #fde9c8",
}
#: How the scoreboard prints its figures (as ``uuvlab score`` does; '-' for none).
FIGURE_FORMATS: dict[Any, str | Callable[[object], str] | None] = {
    "max_abs_deviation_deg": "{:.3f}",
    "mean_deviation_deg": "{:.3f}",
    "std_deviation_deg": "{:.3f}",
    "settling_time_s": "{:.1f}",
}


def _store() -> ResultStore:
    from uuvlab.campaign.store import ResultStore

    return ResultStore(db_path())


def latest_campaign() -> list[str]:
    """The campaign scored last in the database (by ``scored_at``), as a list; [] when it holds none."""
    with _store() as store:
        runs = store.runs()
    if runs.empty:
        return []
    return [str(runs.sort_values("scored_at", kind="stable")["campaign"].iloc[-1])]


def folder_choices() -> list[str]:
    """The datasets' campaign folders, then the uploads folder."""
    root = appkit.datasets_root()
    out = [str(p) for p in sorted(root.iterdir()) if p.is_dir() and not p.name.startswith(".")] if root.is_dir() else []
    out.append(str(appkit.workspace().root / "logs"))
    return out


def source_ui() -> dict[str, Any] | None:
    """Where the runs come from: folders to score now, or a campaign in the database."""
    with _store() as store:
        known = store.campaigns()
    mode = st.radio(
        "Runs",
        ["Score folders", "A campaign already in the database"],
        horizontal=True,
        key="camp_mode",
        index=0,
    )
    if mode == "Score folders":
        folders = st.multiselect(
            "Folders (each is one campaign, named by its campaign.toml)",
            folder_choices(),
            default=folder_choices()[:-1],
            key="camp_folders",
            format_func=lambda p: _rel(p),
        )
        extra = st.text_input("Another folder on this machine (optional)", key="camp_extra")
        name = st.text_input(
            "Campaign name (optional: all folders into this one campaign, e.g. to compare "
            "a re-scored set with an earlier one)",
            key="camp_name",
        )
        rescore = st.checkbox("Score again runs already in the database", key="camp_rescore")
        if st.button("Score", type="primary", key="camp_go"):
            return {
                "mode": "score",
                "folders": folders + ([extra.strip()] if extra.strip() else []),
                "rescore": rescore,
                "name": name.strip() or None,
            }
        return {"mode": "last"}
    if not known:
        st.info("The database holds no campaign yet: score some folders first.")
        return None
    return {"mode": "db", "campaigns": st.multiselect("Campaigns", known, default=known[:1], key="camp_pick")}


def _rel(p: str) -> str:
    """A path as a person reads it: datasets/..., uploads/<name>, else as given."""
    path = Path(p).resolve()
    uploads = (appkit.workspace().root / "logs").resolve()
    if path == uploads:
        return "uploads"
    if uploads in path.parents:
        return f"uploads/{path.name}"
    try:
        return str(path.relative_to(appkit.datasets_root().resolve().parent))
    except ValueError:
        return p


def score_folders(folders: list[str], rescore: bool, name: str | None = None) -> list[str]:
    """Score each folder as a campaign (or all as ``name``) with a progress bar; returns the campaign names."""
    from uuvlab.campaign.plan import plan_campaign
    from uuvlab.campaign.runner import run_campaign

    plans = []
    for folder in folders:
        with appkit.guard(f"{_rel(folder)} not scored"):  # one line per folder; the other folders are scored
            plans.append(plan_campaign([folder], name))
    total = sum(len(p) for p in plans)
    if not total:
        return []
    bar = st.progress(0.0, text=f"scoring {total} runs...")
    done = [0]

    def tick(res: dict[str, Any]) -> None:
        done[0] += 1
        bar.progress(done[0] / total, text=f"{done[0]} / {total}: {res['row']['path']} ({res['status']})")

    names = []
    with _store() as store:
        for tasks in plans:
            run_campaign(tasks, store, workers=0, progress=False, rescore=rescore, on_result=tick)
            if tasks[0].campaign not in names:
                names.append(tasks[0].campaign)
    bar.progress(1.0, text=f"{total} runs scored or already in the database")
    return names


def errors_note(runs: pd.DataFrame) -> None:
    """One line when some runs of the board could not be scored (the reason is in each row's error column)."""
    bad = int((runs["result"] == ERROR).sum()) if "result" in runs else 0
    if bad:
        st.warning(f"{bad} of {len(runs)} runs could not be scored: the error column says why.")


def board(campaigns: list[str]) -> pd.DataFrame:
    """The latest row per run of each campaign, with a readable result column."""
    with _store() as store:
        frames = [latest_per_run(store.runs(c)) for c in campaigns]
    frames = [f for f in frames if not f.empty]
    if not frames:
        return pd.DataFrame(columns=BOARD_COLUMNS)
    runs = pd.concat(frames, ignore_index=True)
    runs["result"] = [verdict(s, p) for s, p in zip(runs["status"], runs["passed"])]
    # why each run came out as it did, as text: the error, the reason it was not evaluated, the failed checks
    reasons = runs["not_evaluated_reason"] if "not_evaluated_reason" in runs else [None] * len(runs)
    runs["why"] = [
        reason_text(s, e, f, r) for s, e, f, r in zip(runs["status"], runs["error"], runs["failures"], reasons)
    ]
    runs["window"] = [run_window(j) for j in runs["score_json"]] if "score_json" in runs else ""
    return runs


def run_window(score_json: object) -> str:
    """The evaluation window a run was scored with, from its stored score ('' when unscored)."""
    if not isinstance(score_json, str):
        return ""
    try:
        return Window.from_dict(json.loads(score_json)["settings"]["window"]).describe()
    except (ValueError, KeyError, TypeError):  # SettingsError is a ValueError
        return ""


def window_caption(runs: pd.DataFrame) -> str:
    """The window in words: one for the board, or, where the runs differ, which runs have which."""
    windows = {f"{c}/{k}": w for c, k, w in zip(runs["campaign"], runs["run_key"], runs["window"]) if w}
    phrase, lines = window_lines(windows)
    if not lines:
        return f"Evaluation window: {phrase}."
    return f"Evaluation {phrase}; the window column says each run's."


def default_pair(runs: pd.DataFrame) -> tuple[str, str] | None:
    """The two most recent campaigns (by ``scored_at``) that share runs, older first; None when none do."""
    if runs.empty:
        return None
    latest = runs.groupby("campaign")["scored_at"].max().sort_values(ascending=False, kind="stable")
    keys = {str(c): set(g["run_key"]) for c, g in runs.groupby("campaign")}
    names = [str(c) for c in latest.index]
    pairs = [(i, j) for j in range(len(names)) for i in range(j) if keys[names[i]] & keys[names[j]]]
    if not pairs:
        return None
    i, j = min(pairs, key=lambda ij: (max(ij), min(ij)))  # the pair whose older member is most recent
    return names[j], names[i]


def _colour(v: Any) -> str:
    return RESULT_COLOURS.get(v, "")


def shown_frame(runs: pd.DataFrame) -> pd.DataFrame:
    """The scoreboard's rows as shown: the board columns, empty text for none, figures as numbers."""
    shown = runs.reindex(columns=BOARD_COLUMNS).reset_index(drop=True)
    for c in ("case_name", "why", "expected", "log_format"):
        shown[c] = shown[c].astype(object).where(shown[c].notna(), "")
    for c in FIGURE_FORMATS:
        shown[c] = pd.to_numeric(shown[c], errors="coerce")
    shown["file"] = [_rel(p) if isinstance(p, str) else "" for p in shown["path"]]
    shown["digest"] = [split_key(k)[1] for k in shown["run_key"]]
    shown["run_key"] = [split_key(k)[0] for k in shown["run_key"]]
    shown["window"] = shown["window"].astype(object).where(shown["window"].notna(), "")
    return shown


def _as_text(value: Any, fmt: Any) -> str:
    """One cell as the table prints it ('' for none)."""
    if value is None or (not isinstance(value, str) and bool(pd.isna(value))):
        return ""
    return fmt.format(value) if isinstance(fmt, str) else str(value)


def text_filter(shown: pd.DataFrame, text: str) -> pd.DataFrame:
    """The rows where any shown column, read as text, contains ``text`` (case-insensitive).

    Each cell is turned into text one by one (an empty cell is ''), so an empty
    column never turns the comparison into NaN and drops every row.
    """
    needle = text.strip().casefold()
    if not needle:
        return shown
    cols = [c for c in SHOWN_COLUMNS + ["path"] if c in shown.columns]
    hits = [
        any(needle in _as_text(row[c], FIGURE_FORMATS.get(c)).casefold() for c in cols) for _, row in shown.iterrows()
    ]
    return shown[hits].reset_index(drop=True)


def scoreboard_ui(runs: pd.DataFrame) -> str | None:
    """The filterable, sortable scoreboard; returns the path of a run the user opens, if any."""
    c1, c2 = st.columns([2, 1])
    text = c1.text_input("Filter (text in any column)", key="camp_filter")
    results = c2.multiselect("Result", list(RESULTS), default=list(RESULTS), key="camp_res")
    shown = text_filter(shown_frame(runs[runs["result"].isin(results)]), text)
    st.caption(f"{len(shown)} of {len(runs)} runs · click a row, then open it in the Mission page")
    event = st.dataframe(
        shown[SHOWN_COLUMNS].style.map(_colour, subset=["result"]).format(FIGURE_FORMATS, na_rep="-"),
        hide_index=True,
        width="stretch",
        on_select="rerun",
        selection_mode="single-row",
        key="camp_board",
        column_config={
            "max_abs_deviation_deg": "max |e| (deg)",
            "mean_deviation_deg": "mean e (deg)",
            "std_deviation_deg": "std e (deg)",
            "settling_time_s": "settling (s)",
            "run_key": "run",
            "case_name": "case",
        },
    )
    rows = list(event.selection.rows)
    picked = shown.iloc[rows[0]]["path"] if rows else None
    if picked is not None and picked != st.session_state.get("_camp_clicked"):
        st.session_state["_camp_clicked"] = picked  # a click on a row goes straight to its Mission page
        return str(picked)
    options = list(shown["path"])
    choice = (
        st.selectbox(
            "Run to open",
            options,
            index=options.index(picked) if picked in options else 0,
            format_func=lambda p: _rel(p),
            key="camp_open_pick",
        )
        if options
        else None
    )
    if choice and st.button("Open in the Mission page", key="camp_open"):
        return str(choice)
    return None


def compare_ui() -> None:
    """Two campaigns of the database, run by run."""
    from uuvlab.campaign.compare import RANKABLE, compare_campaigns, unmatched_text

    with _store() as store:
        known = store.campaigns()
    if len(known) < 2:
        st.caption("Comparison needs two campaigns in the database.")
        return
    with _store() as store:
        pair = default_pair(store.runs()) or (known[0], known[1])
    c = st.columns(3)
    a = c[0].selectbox("Campaign A", known, index=known.index(pair[0]), key="cmp_a")
    b = c[1].selectbox("Campaign B", known, index=known.index(pair[1]), key="cmp_b")
    metric = c[2].selectbox("by", sorted(RANKABLE), index=sorted(RANKABLE).index("std_deviation_deg"), key="cmp_m")
    st.caption(
        "Runs are matched by run key (the campaign.toml case, else the file's path within the scored "
        "folder): score the same test matrix twice (new software, new settings, another name) to compare."
    )
    with _store() as store:
        cmp = compare_campaigns(store, a, b, metric=metric)
    s = cmp.summary
    st.markdown(
        f"matched {s['matched']} runs: **{s['better']} better, {s['worse']} worse, {s['same']} same**; "
        f"mean {appkit.fmt3(s['mean_a'])} → {appkit.fmt3(s['mean_b'])}; " + unmatched_text(s).replace("->", "→")
    )
    table = cmp.table.copy()
    table.insert(1, "digest", [split_key(k)[1] for k in table["run_key"]])
    table["run_key"] = [split_key(k)[0] for k in table["run_key"]]
    st.dataframe(table, hide_index=True, width="stretch", column_config={"run_key": "run"})
    from views.settings import settings_diff_table  # the settings that differ between A and B (issue 14)

    settings_diff_table(a, b, db=db_path(), key="cmp_settings")


def export_ui(runs: pd.DataFrame, title: str) -> None:
    """CSV and HTML downloads of the scoreboard (the same files ``uuvlab score --csv/--html`` writes)."""
    from uuvlab.campaign.report import csv_frame, html_report

    c1, c2 = st.columns(2)
    c1.download_button(
        "Download CSV", csv_frame(runs).to_csv(index=False), file_name="scoreboard.csv", mime="text/csv", key="dl_csv"
    )
    c2.download_button(
        "Download HTML", html_report(runs, title), file_name="scoreboard.html", mime="text/html", key="dl_html"
    )


st.title("Campaign")
with appkit.guard("Results database"):
    database_ui()
with appkit.guard("Campaign"):  # any error: one line, never a traceback
    src = source_ui()
    if src and src["mode"] == "score":
        st.session_state["camp_shown"] = score_folders(src["folders"], src["rescore"], src["name"])
    elif src and src["mode"] == "db":
        st.session_state["camp_shown"] = src["campaigns"]
    # nothing chosen yet: the campaign scored last (on this page or with `uuvlab score`)
    shown_names = st.session_state.get("camp_shown") or latest_campaign()
    if shown_names:
        runs = board(shown_names)
        st.subheader("Scoreboard: " + ", ".join(shown_names))
        st.caption(window_caption(runs))
        errors_note(runs)
        path = scoreboard_ui(runs)
        if path:
            entry = appkit.workspace().register(path)
            appkit.request_log(entry.sha256)
            st.switch_page(appkit.PAGES["mission"])
        st.plotly_chart(distributions_figure(runs), key="camp_dist")
        export_ui(runs, "uuvlab scoreboard: " + ", ".join(shown_names))
        # the report of the run picked in "Run to open" (as uuvlab report gives it)
        report_download(st.session_state.get("camp_open_pick"), key="campaign_report")
with appkit.guard("Comparison"):
    st.subheader("Compare two campaigns")
    compare_ui()
