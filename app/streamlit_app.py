"""uuvlab dashboard: ``streamlit run app/streamlit_app.py`` (or ``make run``).

Five pages over uuvlab's API: Logs (upload, library, topics, signal map,
issues), Mission (one run's deviation dashboard and Table 6), Replay
(recorded vs re-run, what-if), Campaign (scoreboards in DuckDB) and Compare runs
(several runs overlaid on one axis).
"""

from __future__ import annotations

import sys
from pathlib import Path

import streamlit as st

_HERE = Path(__file__).resolve().parent


def _add_import_paths() -> None:
    """The app's helpers (``appkit``) and, from a checkout, uuvlab itself become importable."""
    for p in (str(_HERE), str(_HERE.parent)):
        if p not in sys.path:
            sys.path.insert(0, p)


def main() -> None:
    """Set up the page, register the five pages, draw the sidebar's log picker and run the page."""
    _add_import_paths()
    import appkit  # only importable once its folder is on sys.path (above)

    # "auto" at 240 px: folded away on a small screen (the log picker one click away), open and narrow on
    # others, so an 800 px window keeps ~560 px for the plots
    st.set_page_config(page_title="uuvlab", page_icon=":ocean:", layout="wide", initial_sidebar_state=240)
    pages = {
        "logs": st.Page(str(_HERE / "views" / "logs.py"), title="Logs", icon=":material/folder_open:", default=True),
        "mission": st.Page(str(_HERE / "views" / "mission.py"), title="Mission", icon=":material/explore:"),
        "replay": st.Page(str(_HERE / "views" / "replay.py"), title="Replay", icon=":material/replay:"),
        "campaign": st.Page(str(_HERE / "views" / "campaign.py"), title="Campaign", icon=":material/leaderboard:"),
        "compare": st.Page(str(_HERE / "views" / "compare.py"), title="Compare runs", icon=":material/compare:"),
    }
    appkit.PAGES.update(pages)
    nav = st.navigation(list(pages.values()))
    st.sidebar.title("uuvlab")
    with st.sidebar, appkit.guard("Library"):  # e.g. an unreadable index.json: one line, the pages still run
        appkit.log_picker_ui()
    nav.run()


main()
