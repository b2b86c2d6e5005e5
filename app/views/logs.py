"""Logs page: upload logs or pick one of the library; format, duration, topics, signal map, issues."""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, Any

import appkit
import pandas as pd
import streamlit as st

from uuvlab.errors import UuvlabError
from uuvlab.logs.detect import LOG_SUFFIXES, accepted_logs
from uuvlab.logs.units import thrust_label
from uuvlab.workspace import LogEntry

if TYPE_CHECKING:
    from streamlit.runtime.uploaded_file_manager import UploadedFile

    from uuvlab.logs.model import MissionLog


def upload_ui() -> list[UploadedFile]:
    """The uploader: returns the files the user dropped (Streamlit UploadedFile objects)."""
    limit = st.get_option("server.maxUploadSize")
    files = st.file_uploader(
        f"Upload logs: {accepted_logs()} (up to {limit} MB each)",
        type=[s.lstrip(".") for s in LOG_SUFFIXES],
        accept_multiple_files=True,
        key="uploads",
    )
    return list(files or [])


def handle_uploads(files: list[UploadedFile]) -> list[LogEntry]:
    """Store each upload in the workspace and read it once; each file's outcome is one line.

    An upload that cannot be opened is not kept (the user sees why, and nothing
    broken is left in the library); one that opens is kept even when it is empty
    or holds no vehicle signals, and says so. The outcome of each file is
    remembered for the session and shown again on every run while the file is in
    the uploader, so one file's failure never hides another's message.
    """
    ws = appkit.workspace()
    done: list[LogEntry] = []
    seen: dict[str, dict[str, Any]] = st.session_state.setdefault("_uploads_seen", {})
    for f in files:
        fid = f.file_id or f"{f.name}:{f.size}"
        if fid not in seen:
            seen[fid] = _store_upload(f)
        outcome = seen[fid]
        _show_outcome(outcome)
        if outcome["sha"]:
            try:
                done.append(ws.get(outcome["sha"]))
            except UuvlabError:
                pass  # removed from the library since
    return done


def _outcome(level: str, text: str, sha: str = "", failure: appkit.Failure | None = None) -> dict[str, Any]:
    if failure is not None and not failure.internal:  # the user's file name, not the server's path of it
        failure = replace(failure, message=failure.short)
    return {"level": level, "text": text, "sha": sha, "failure": failure}


def _store_upload(f: UploadedFile) -> dict[str, Any]:
    """Add one upload to the library and open it; the outcome to show (and the entry's sha256 if kept)."""
    ws = appkit.workspace()
    if f.size > ws.max_upload_bytes:
        return _outcome(
            "error", f"{f.name}: refused, larger than the upload limit of {ws.max_upload_bytes // 2**20} MB"
        )
    try:
        known = {e.sha256 for e in ws.entries()}
        entry = ws.add_upload(f.name, f)
    except Exception as err:  # noqa: BLE001 -- any failure of one file is that file's one-line outcome
        return _outcome("error", f"{f.name}: upload refused", failure=appkit.failure_of(err))
    try:
        log = appkit.load_log(entry)
    except UuvlabError as err:  # load_log raises only Unusable (internal errors included)
        if entry.sha256 not in known:
            ws.remove(entry.sha256)  # not kept: it could never be used
        return _outcome("error", f"{f.name} is not a readable log", failure=appkit.failure_of(err))
    if entry.sha256 in known:
        return _outcome("info", f"{f.name}: already in the library as {entry.name} (one copy kept).", entry.sha256)
    note = appkit.log_note(log)
    if note is not None:
        return _outcome("warning", f"{f.name}: added to the library; {note[1]}.", entry.sha256)
    return _outcome("success", f"{f.name}: added to the library.", entry.sha256)


def _show_outcome(outcome: dict[str, Any]) -> None:
    failure = outcome["failure"]
    if failure is not None:
        appkit.show_failure(failure, outcome["text"])
    else:
        {"success": st.success, "info": st.info, "warning": st.warning}.get(outcome["level"], st.error)(outcome["text"])


def details(entry: LogEntry) -> None:
    """Format, duration, topics, signal map (editable) and issues of one log; one line if it cannot be read."""
    with appkit.guard(f"{entry.name} cannot be read"):
        log = appkit.load_log(entry)
        appkit.note_ui(entry.name, log)
        summary_ui(entry, log)
        with st.expander("Signal map (topic map TOML): where each signal was read from", expanded=False):
            signal_map_ui(entry, log)
    remove_ui(entry)


def remove_ui(entry: LogEntry) -> None:
    """A button that forgets a log (an upload is deleted; a dataset's files stay where they are)."""
    what = "Delete this upload from the library" if entry.source == "upload" else "Forget this log (files stay)"
    if st.button(what, key=f"remove_{entry.sha256}"):
        appkit.workspace().remove(entry.sha256)
        st.rerun()


def topics_frame(log: MissionLog) -> pd.DataFrame:
    """One row per topic (name, type, messages, rate), indexed by topic; no rows for a log without topics."""
    rows = [
        {"topic": t.name, "type": t.msgtype, "messages": t.count, "rate (Hz)": f"{t.rate_hz:.2f}"}
        for t in log.meta.topics
    ]
    return pd.DataFrame(rows, columns=["topic", "type", "messages", "rate (Hz)"]).set_index("topic")


def summary_ui(entry: LogEntry, log: MissionLog) -> None:
    """Format, duration, message count, topics and issues of one log."""
    m = log.meta
    st.subheader(entry.name)
    c = st.columns(4)
    c[0].metric("format", m.format)
    c[1].metric("duration", f"{m.duration_s:.1f} s")
    c[2].metric("messages", f"{m.message_count}")
    damage, total = appkit.issue_counts(log)
    c[3].metric("issues", f"{total}", help=f"{damage} of them say the log is damaged; the others what it lacks")
    thrust = f" · thrusters: {thrust_label(m.thrust_unit)}" if len(log.thrusters) else ""  # units follow the data
    st.caption(f"`{m.path}` · sha256 `{m.sha256}` · software {log.software_version or 'not recorded'}{thrust}")
    st.markdown("**Topics**")
    topics = topics_frame(log)
    if topics.empty:
        st.caption("No topics in this log.")
    else:
        st.table(topics)
    st.markdown("**Issues**")
    rows = appkit.issue_rows(log)
    if rows:
        st.dataframe(pd.DataFrame(rows), hide_index=True, width="stretch")
    else:
        st.caption("No issues found.")


def _save_map(entry: LogEntry, text: str, editor_key: str = "") -> None:
    """Save ``text`` as the log's map and read the log with it; refused (the map in use kept) with one message.

    ``editor_key``: the TOML editor (not drawn yet in this run) to show the saved map in.
    """
    ws = appkit.workspace()
    saved = ws.map_path(entry.sha256)
    before = saved.read_text(encoding="utf-8") if saved is not None else None
    try:
        ws.save_map(entry.sha256, text)  # checked by the log layer's parser first
        appkit.load_log(entry)
    except UuvlabError as err:  # load_log's Unusable included (an internal error keeps its details)
        # back to the map that was in use: a map that parses but reads nothing is refused too
        if before is not None:
            ws.save_map(entry.sha256, before)
        else:
            ws.clear_map(entry.sha256)
        appkit.show_error(err, "Topic map not saved")
    else:
        if editor_key:
            st.session_state[editor_key] = appkit.load_log(entry).signal_map.to_toml()
        st.rerun()


def signal_map_ui(entry: LogEntry, log: MissionLog) -> None:
    """The signal map the log was read with: a form of dropdowns beside the TOML editor, either saved per log."""
    ws, sm = appkit.workspace(), log.signal_map
    if sm.guessed:
        st.caption("Guessed: " + "; ".join(sm.guessed))
    if sm.missing:
        st.warning("Missing: " + "; ".join(sm.missing))
    saved = ws.map_path(entry.sha256)
    form, editor = st.columns(2)
    with form:
        st.caption("Choose where each signal is, from what the log holds")
        from views.map_form import map_form_ui  # heading, target, the four probes, the thrusters (issue 14)

        from_form = map_form_ui(entry, log)
    if from_form is not None:
        _save_map(entry, from_form, editor_key=f"map_{entry.sha256}")
    editor_key = f"map_{entry.sha256}"
    if editor_key not in st.session_state:
        # the text lives in the session state only: a widget given a value too while the form's
        # save sets its state makes Streamlit warn on the page
        st.session_state[editor_key] = sm.to_toml()
    text = editor.text_area("Edit and save to read this log with another map", height=260, key=editor_key)
    b1, b2 = st.columns(2)
    if b1.button("Save topic map and re-read", key=f"save_{entry.sha256}"):
        _save_map(entry, text)
    if saved is not None and b2.button("Forget the saved map (use the guess)", key=f"clear_{entry.sha256}"):
        ws.clear_map(entry.sha256)
        st.rerun()
    if saved is not None:
        st.caption(f"Saved map: `{saved.name}` in the workspace")


st.title("Logs")
st.caption(
    "Upload logs or pick one from the library (sidebar). Uploads are stored once per content (sha256) in the workspace."
)
new = handle_uploads(upload_ui())
if new and new[-1].sha256 != st.session_state.get("_upload_selected"):
    st.session_state["_upload_selected"] = new[-1].sha256  # once per upload: the user may pick another log after
    if st.session_state.get(appkit.LOG_KEY) != new[-1].sha256:
        appkit.request_log(new[-1].sha256)
        st.rerun()

entry = appkit.selected_entry()
if entry is not None:
    details(entry)
    appkit.page_link("mission", "Open this run in the Mission page →")
for other in [e for e in new if entry is None or e.sha256 != entry.sha256]:
    with st.expander(f"Also uploaded: {other.name}"):  # several files dropped at once: each one's details
        details(other)

with st.expander("Library", expanded=entry is None), appkit.guard("Library"):
    lib = appkit.workspace().entries()
    st.dataframe(
        pd.DataFrame(
            [
                {
                    "name": e.name,
                    "source": e.source,
                    "size (kB)": round(e.size_bytes / 1024, 1),
                    "sha256": e.sha256[:16],
                }
                for e in lib
            ]
        ),
        hide_index=True,
        width="stretch",
    )
