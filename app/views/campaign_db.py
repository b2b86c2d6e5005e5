"""The Campaign page's results database: the workspace's (``uuvlab score``'s default too), or any .duckdb file.

The page reads and writes ``db_path()``: the file opened here (a path on the
server's machine, or an upload kept in the workspace under its digest), else
the workspace's ``uuvlab.duckdb``, which is where ``uuvlab score`` writes by
default: what the command line scored is on the page without any flag.
"""

from __future__ import annotations

from pathlib import Path

import appkit
import streamlit as st

DB_KEY = "camp_db"  # the results database the user opened (None: the workspace's, the CLI's default)


def db_path() -> Path:
    """The results database this page reads and writes: the one opened here, else the workspace's.

    The workspace's is ``uuvlab score``'s default too (``campaign.store.default_db``): what
    the command line scored is here without any flag.
    """
    chosen = st.session_state.get(DB_KEY)
    return Path(chosen) if chosen else appkit.workspace().db_path


def database_ui() -> None:
    """Which results database the page shows: the workspace's, a .duckdb path, or an uploaded .duckdb file."""
    with st.expander(f"Results database: `{db_path()}`"):
        typed = st.text_input("Open a .duckdb file on this machine (path)", key="camp_db_path")
        up = st.file_uploader("or upload one", type=["duckdb"], key="camp_db_upload")
        c1, c2 = st.columns(2)
        if c1.button("Open", key="camp_db_open") and (typed.strip() or up is not None):
            target = _uploaded_db(up.name, up.getvalue()) if up is not None else Path(typed.strip()).expanduser()
            _open_db(target)
        if st.session_state.get(DB_KEY) and c2.button("Back to the workspace's database", key="camp_db_reset"):
            st.session_state[DB_KEY] = None
            st.session_state["camp_shown"] = []
            st.rerun()


def _uploaded_db(name: str, data: bytes) -> Path:
    """An uploaded results database, kept in the workspace under its digest (written whole)."""
    import hashlib

    folder = appkit.workspace().root / "databases"
    folder.mkdir(parents=True, exist_ok=True)
    dest = folder / f"{hashlib.sha256(data).hexdigest()[:16]}.duckdb"
    if not dest.exists():
        part = dest.with_suffix(".part")  # renamed into place once complete: never half a database
        part.write_bytes(data)
        part.replace(dest)
    return dest


def _open_db(path: Path) -> None:
    """Make ``path`` the page's database when it is a results database (else one line says why)."""
    from uuvlab.campaign.store import ResultStore

    if path.suffix != ".duckdb" or not path.is_file():
        st.error(f"{path.name}: not a .duckdb file on this machine")
        return
    with ResultStore(path, read_only=True) as store:  # a StoreError (not a database) becomes one line
        store.campaigns()
    st.session_state[DB_KEY] = str(path)
    st.session_state["camp_shown"] = []
    st.rerun()
