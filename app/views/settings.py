"""The settings a log records, and those that differ between two logs or two campaigns (issue 14).

A log's settings are what ``uuvlab diff`` compares (``uuvlab.logs.settings.log_settings``):
the controller config a uuvlab log recorded (flattened: ``pid.kp``, ``planner.p_m``, ...)
and its software version; an ArduPilot log's parameters (``PARM`` / ``PARAM_VALUE``) and
firmware banner. The Mission page lists them (``settings_table``), the Campaign page's
comparison shows those that differ between its two campaigns (``settings_diff_table``).

Reading them costs a pass over the file, so the loaders are ``st.cache_data``, keyed by
the file's path, size and modification time (a re-scored campaign's database, a log
replaced in place, is read again).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import appkit
import pandas as pd
import streamlit as st

from uuvlab.metrics.format import fmt_setting

if TYPE_CHECKING:
    from uuvlab.logs.settings import SettingsDiff
    from uuvlab.workspace import LogEntry

#: what a log's settings are, in the words of the page
KIND_TEXT = {
    "controller config": "the controller config the log recorded",
    "ArduPilot parameters": "the ArduPilot parameters (PARM / PARAM_VALUE) and firmware the log recorded",
}


def _stamp(path: str | Path) -> tuple[int, int]:
    """(size, modification time in ns) of a file: part of a cache key, so a changed file is read again."""
    st_ = os.stat(path)
    return st_.st_size, st_.st_mtime_ns


@st.cache_data(show_spinner="Reading the log's settings...", max_entries=64)
def load_log_settings(path: str, stamp: tuple[int, int]) -> tuple[dict[str, Any], str]:
    """A log's settings and their kind (``uuvlab.logs.settings.log_settings``); ``stamp`` keys the cache."""
    from uuvlab.logs.settings import log_settings

    settings, kind = log_settings(path)
    return dict(settings), kind


@st.cache_data(show_spinner="Comparing the settings...", max_entries=32)
def load_diff(a: str, b: str, db: str | None, stamps: tuple[tuple[int, int], ...]) -> SettingsDiff:
    """The settings that differ: campaigns ``a`` and ``b`` of the store ``db``, else the logs ``a`` and ``b``."""
    from uuvlab.campaign.diff import diff_campaigns
    from uuvlab.logs.settings import diff_logs

    return diff_logs(a, b) if db is None else diff_campaigns(db, a, b)


def settings_frame(settings: dict[str, Any]) -> pd.DataFrame:
    """One row per setting, sorted by name: ``setting``, ``value`` (as ``shown``)."""
    rows = [(k, fmt_setting(settings[k])) for k in sorted(settings)]
    return pd.DataFrame(rows, columns=["setting", "value"])


def settings_table(entry: LogEntry, key: str = "log_settings") -> None:
    """An expander listing the settings ``entry``'s log records (or one line saying it records none).

    Read only once the expander is opened: a tlog's parameters take a pass over every message
    (about 4 s for tests/data/ardusub/small.tlog), which the page's first render need not wait for.
    """
    with st.expander("Settings recorded in the log", key=f"{key}_open", on_change="rerun") as box:
        if not box.open:
            return
        with appkit.guard(f"{entry.name}: its settings cannot be read"):
            settings, kind = load_log_settings(entry.path, _stamp(entry.path))
            if not settings:
                st.caption(f"{entry.name} records no settings (no controller config, no ArduPilot parameters).")
                return
            st.caption(
                f"{entry.name}: {len(settings)} settings, {KIND_TEXT.get(kind, kind)}; "
                "`uuvlab diff` compares them with another log's."
            )
            st.dataframe(settings_frame(settings), hide_index=True, width="stretch", key=key)


def diff_frame(d: SettingsDiff) -> pd.DataFrame:
    """One row per differing setting: ``setting`` and a column per side named after it (values as ``shown``)."""
    frame = d.to_pandas()
    names = (d.a, d.b) if d.a != d.b else (f"A: {d.a}", f"B: {d.b}")
    out = pd.DataFrame({"setting": frame["setting"]})
    out[names[0]] = [fmt_setting(v) for v in frame["a"]]
    out[names[1]] = [fmt_setting(v) for v in frame["b"]]
    return out


def settings_diff_table(a: str, b: str, *, db: str | Path | None = None, key: str = "settings_diff") -> None:
    """The settings that differ between campaigns ``a`` and ``b`` of ``db``, or (no ``db``) the logs ``a`` and ``b``.

    In an expander, read once it is opened (a campaign's settings read every run's log again:
    7.3 s for two campaigns holding the ArduSub .BIN and .tlog, 1.9 s for two of the 13-run
    pool campaign). A table with a column per side, the count of equal settings, and the notes
    (a run whose log could not be read again, a log that records no settings). Any error is one line.
    """
    with st.expander(f"Settings that differ: {a} / {b}", key=f"{key}_open", on_change="rerun") as box:
        if not box.open:
            return
        with appkit.guard("The settings cannot be compared"):
            stamps = (_stamp(db),) if db is not None else (_stamp(a), _stamp(b))
            d = load_diff(a, b, None if db is None else str(db), stamps)
            st.markdown(f"**{len(d.differences)} settings differ, {d.same} the same**")
            for note in d.notes:
                st.caption(f"Note: {note}")
            if d.identical:
                st.caption(f"{d.a} and {d.b} have the same settings.")
            else:
                st.dataframe(diff_frame(d), hide_index=True, width="stretch", key=key)
