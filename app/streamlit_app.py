"""uuvlab dashboard: ``streamlit run app/streamlit_app.py`` (or ``make run``).

Four pages over uuvlab's API: Logs (upload, library, topics, signal map,
issues), Mission (one run's deviation dashboard and Table 6), Replay
(recorded vs re-run, what-if) and Campaign (scoreboards in DuckDB).
"""

from __future__ import annotations

import sys
from pathlib import Path

_HERE = Path(__file__).resolve().parent
for p in (str(_HERE), str(_HERE.parent)):
    if p not in sys.path:  # the app's helpers and, from a checkout, uuvlab itself
        sys.path.insert(0, p)

import appkit  # noqa: E402
import streamlit as st  # noqa: E402

st.set_page_config(page_title="uuvlab", page_icon=":ocean:", layout="wide")

pages = {
    "logs": st.Page(str(_HERE / "views" / "logs.py"), title="Logs", icon=":material/folder_open:", default=True),
    "mission": st.Page(str(_HERE / "views" / "mission.py"), title="Mission", icon=":material/explore:"),
    "replay": st.Page(str(_HERE / "views" / "replay.py"), title="Replay", icon=":material/replay:"),
    "campaign": st.Page(str(_HERE / "views" / "campaign.py"), title="Campaign", icon=":material/leaderboard:"),
}
appkit.PAGES.update(pages)
nav = st.navigation(list(pages.values()))
st.sidebar.title("uuvlab")
appkit.log_picker_ui()
nav.run()
