"""Logs page: upload logs or pick one of the library; format, duration, topics, signal map, issues."""

from __future__ import annotations

from typing import TYPE_CHECKING

import appkit
import pandas as pd
import streamlit as st

from uuvlab.errors import UuvlabError
from uuvlab.logs.detect import LOG_SUFFIXES
from uuvlab.workspace import LogEntry

if TYPE_CHECKING:
    from streamlit.runtime.uploaded_file_manager import UploadedFile

    from uuvlab.logs.model import MissionLog
    from uuvlab.logs.topicmap import TopicMap


def upload_ui() -> list[UploadedFile]:
    """The uploader: returns the files the user dropped (Streamlit UploadedFile objects)."""
    limit = st.get_option("server.maxUploadSize")
    files = st.file_uploader(
        f"Upload logs: ROS 1 .bag, .mcap, ROS 2 .db3, or a .zip of a ROS 2 bag folder (up to {limit} MB each)",
        type=[s.lstrip(".") for s in LOG_SUFFIXES],
        accept_multiple_files=True,
        key="uploads",
    )
    return list(files or [])


def handle_uploads(files: list[UploadedFile]) -> list[LogEntry]:
    """Store each upload in the workspace and read it once; a bad one is removed and reported."""
    ws = appkit.workspace()
    done: list[LogEntry] = []
    seen = st.session_state.setdefault("_uploads_seen", {})
    for f in files:
        fid = f.file_id or f"{f.name}:{f.size}"
        if fid in seen:
            if seen[fid]:
                done.append(ws.get(seen[fid]))
            continue
        if f.size > ws.max_upload_bytes:
            st.error(f"{f.name}: refused, larger than the upload limit of {ws.max_upload_bytes // 2**20} MB")
            seen[fid] = ""
            continue
        known = {e.sha256 for e in ws.entries()}
        try:
            entry = ws.add_upload(f.name, f)
        except UuvlabError as err:
            appkit.show_error(err, "Upload refused")
            seen[fid] = ""
            continue
        try:
            appkit.load_log(entry)
        except UuvlabError as err:
            if entry.sha256 not in known:
                ws.remove(entry.sha256)
            appkit.show_error(err, f"{f.name} is not a readable log")
            seen[fid] = ""
            continue
        if entry.sha256 in known:
            st.info(f"{f.name}: already in the library as {entry.name} (one copy kept).")
        else:
            st.success(f"{f.name}: added to the library.")
        seen[fid] = entry.sha256
        done.append(entry)
    return done


def details(entry: LogEntry) -> None:
    """Format, duration, topics, signal map (editable) and issues of one log."""
    try:
        log = appkit.load_log(entry)
    except UuvlabError as err:
        appkit.show_error(err, f"{entry.name} cannot be read")
        return
    summary_ui(entry, log)
    with st.expander("Signal map (topic map TOML): where each signal was read from", expanded=False):
        signal_map_ui(entry, log.signal_map)


def summary_ui(entry: LogEntry, log: MissionLog) -> None:
    """Format, duration, message count, topics and issues of one log."""
    m = log.meta
    st.subheader(entry.name)
    c = st.columns(4)
    c[0].metric("format", m.format)
    c[1].metric("duration", f"{m.duration_s:.1f} s")
    c[2].metric("messages", f"{m.message_count}")
    c[3].metric("issues", f"{len(log.issues)}")
    st.caption(f"`{m.path}` · sha256 `{m.sha256}` · software {log.software_version or 'not recorded'}")
    st.markdown("**Topics**")
    st.table(
        pd.DataFrame(
            [
                {"topic": t.name, "type": t.msgtype, "messages": t.count, "rate (Hz)": f"{t.rate_hz:.2f}"}
                for t in m.topics
            ]
        ).set_index("topic")
    )
    st.markdown("**Issues**")
    rows = appkit.issue_rows(log)
    if rows:
        st.dataframe(pd.DataFrame(rows), hide_index=True, width="stretch")
    else:
        st.caption("No issues found.")


def signal_map_ui(entry: LogEntry, sm: TopicMap) -> None:
    """The signal map the log was read with, editable: saved per log and the log read again."""
    ws = appkit.workspace()
    if sm.guessed:
        st.caption("Guessed: " + "; ".join(sm.guessed))
    if sm.missing:
        st.warning("Missing: " + "; ".join(sm.missing))
    saved = ws.map_path(entry.sha256)
    text = st.text_area(
        "Edit and save to read this log with another map", sm.to_toml(), height=260, key=f"map_{entry.sha256}"
    )
    b1, b2 = st.columns(2)
    if b1.button("Save topic map and re-read", key=f"save_{entry.sha256}"):
        before = saved.read_text(encoding="utf-8") if saved is not None else None
        try:
            ws.save_map(entry.sha256, text)  # checked by the log layer's parser first
            appkit.load_log(entry)
        except UuvlabError as err:
            # back to the map that was in use: a map that parses but reads nothing is refused too
            if before is not None:
                ws.save_map(entry.sha256, before)
            else:
                ws.clear_map(entry.sha256)
            appkit.show_error(err, "Topic map not saved")
        else:
            st.rerun()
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
if new and st.session_state.get(appkit.LOG_KEY) != new[-1].sha256:
    appkit.request_log(new[-1].sha256)
    st.rerun()

entry = appkit.selected_entry()
if entry is not None:
    details(entry)
    appkit.page_link("mission", "Open this run in the Mission page →")
for other in [e for e in new if entry is None or e.sha256 != entry.sha256]:
    with st.expander(f"Also uploaded: {other.name}"):  # several files dropped at once: each one's details
        details(other)

with st.expander("Library", expanded=entry is None):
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
