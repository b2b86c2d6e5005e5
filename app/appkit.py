"""What every page shares: the workspace, cached loaders over uuvlab's API, and ``*_ui`` helpers.

Caching: a ``MissionLog`` holds several DataFrames and is read-only once
built, so it is kept with ``st.cache_resource`` (one object shared by every
session, no pickling) keyed by the log's path, sha256 and topic map text.
Scores and replays are cached the same way, keyed by what decides them.
A log the log layer refuses (a ``UuvlabError``) is cached too, as its
``Failure`` (the one-line message), so a damaged log that takes seconds to
refuse is refused once; an unexpected error is not cached (it may be transient).
Nothing here computes anything itself: every number comes from uuvlab.

Unusable logs: every page draws what could fail inside ``guard(what)``, which
turns a uuvlab error (``UuvlabError``: ``LogError`` and the others) into one
``st.error`` line, and anything unexpected into the line "internal error,
please report" with the traceback in an expander, never a page exception.
"""

from __future__ import annotations

import json
import os
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import streamlit as st

from uuvlab.errors import UuvlabError
from uuvlab.logs.issues import NO_MESSAGES
from uuvlab.metrics.format import fmt_value
from uuvlab.workspace import LogEntry, Workspace, repo_root

if TYPE_CHECKING:
    from streamlit.navigation.page import StreamlitPage

    from uuvlab.logs.model import MissionLog
    from uuvlab.metrics.score import RunScore, ScoreSettings
    from uuvlab.metrics.windows import Window
    from uuvlab.replay.result import ReplayResult

LOG_KEY = "log_sha"  # the sidebar's selected log (sha256)
NEXT_LOG = "_next_log"  # a page asks for another log; applied before the sidebar is drawn
PAGES: dict[str, StreamlitPage] = {}  # filled by the entry script: name -> st.Page


def datasets_root() -> Path:
    """``$UUVLAB_DATASETS``, else the repository's ``datasets/``."""
    env = os.environ.get("UUVLAB_DATASETS")
    return Path(env) if env else repo_root() / "datasets"


@st.cache_resource(show_spinner=False)
def _workspace(root: str, max_upload_bytes: int) -> Workspace:
    ws = Workspace(root or None, max_upload_bytes=max_upload_bytes)
    ds = datasets_root()
    if ds.is_dir():
        try:
            ws.preload(ds)
        except UuvlabError:
            pass  # an empty or odd datasets folder leaves the library to uploads
    return ws


def workspace() -> Workspace:
    """The workspace of this server (datasets preloaded once)."""
    limit_mb = float(st.get_option("server.maxUploadSize") or 1024)
    return _workspace(os.environ.get("UUVLAB_WORKSPACE", ""), int(limit_mb * 1024 * 1024))


def _map_text(ws: Workspace, sha: str) -> str:
    p = ws.map_path(sha)
    return p.read_text(encoding="utf-8") if p else ""


# --- unusable logs: one line, never a traceback -----------------------------------


@dataclass(frozen=True)
class Failure:
    """Why something could not be done: one line, and for an unexpected error the details."""

    message: str
    internal: bool = False  # not a uuvlab error: a bug to report
    details: str = ""  # the traceback of an internal error
    problem: str = ""  # the message without the file's path (a log or workspace error's ``problem``)

    @property
    def short(self) -> str:
        """The message without the server's path of the file, when the error gave one apart."""
        return self.problem or self.message


class Unusable(UuvlabError):
    """A log (or a result of it) that cannot be used; carries the ``Failure`` shown for it."""

    def __init__(self, failure: Failure) -> None:
        self.failure = failure
        super().__init__(failure.message)


def one_line(text: object) -> str:
    """A message on one line (a reader's message may hold newlines), at most 400 characters."""
    flat = " ".join(str(text).split())
    return flat if len(flat) <= 400 else flat[:399] + "…"


def failure_of(err: BaseException) -> Failure:
    """The ``Failure`` of an exception: a uuvlab error's own message, else an internal error."""
    if isinstance(err, Unusable):
        return err.failure
    if isinstance(err, UuvlabError):
        problem = getattr(err, "problem", None)  # LogError and WorkspaceError: the message minus the path
        return Failure(one_line(err), problem=one_line(problem) if isinstance(problem, str) else "")
    text = "".join(traceback.format_exception(type(err), err, err.__traceback__))
    return Failure(f"internal error, please report ({type(err).__name__}: {one_line(err)[:160]})", True, text)


def show_failure(failure: Failure, what: str) -> None:
    """One ``st.error`` line ``what: message``; an internal error's traceback goes in an expander."""
    st.error(f"{what}: {failure.message}")
    if failure.internal:
        with st.expander("Details for the report"):
            st.code(failure.details, language=None)


@contextmanager
def guard(what: str) -> Iterator[None]:
    """Run a part of a page: any error becomes one line (``show_failure``), the page goes on.

    Streamlit's own st.rerun / st.stop / st.switch_page pass through (they are
    not ``Exception`` subclasses).
    """
    try:
        yield
    except Exception as err:  # noqa: BLE001 -- the page's last line of defence: shown as one line, never raised
        show_failure(failure_of(err), what)


@st.cache_resource(show_spinner="Reading the log...", max_entries=32)
def _open_cached(path: str, sha: str, map_text: str) -> MissionLog | Failure:
    from uuvlab.logs.open import open_log
    from uuvlab.logs.topicmap import parse_map

    try:
        tm = parse_map(map_text, f"topic map of {Path(path).name}") if map_text else None
        return open_log(path, tm)
    except UuvlabError as err:  # the log layer's refusal: the same every time, so kept (a bomb is refused once)
        return failure_of(err)


def _load_log(path: str, sha: str, map_text: str) -> MissionLog:
    try:
        got = _open_cached(path, sha, map_text)
    except Exception as err:  # a bug (maybe transient, e.g. MemoryError): not cached; re-raised as one line
        raise Unusable(failure_of(err)) from err
    if isinstance(got, Failure):
        raise Unusable(got)
    return got


def load_log(entry: LogEntry) -> MissionLog:
    """The MissionLog of a library entry, read with its saved topic map (if any).

    Raises ``Unusable`` (a ``UuvlabError``) with the one-line reason when the log cannot be opened.
    """
    return _load_log(entry.path, entry.sha256, _map_text(workspace(), entry.sha256))


def log_note(log: MissionLog) -> tuple[str, str] | None:
    """What a page says first about a log it can open but not fully use: (level, one line), or None.

    ``"info"`` for a log that holds no messages; ``"warning"`` for one read with
    damage issues, or without a compass heading (not a vehicle log); None otherwise.
    """
    if log.meta.message_count == 0:
        return "info", f"{NO_MESSAGES}: nothing to show, score or replay"
    damage, total = issue_counts(log)
    if damage:
        # the Logs page's "issues" metric counts every issue: the note names both counts, so the two agree
        plural = "s" if damage != 1 else ""
        return (
            "warning",
            f"read with {damage} damage issue{plural} ({total} issues in all: see the Issues on the Logs page)",
        )
    missing = [i.message for i in log.issues if i.code == "signal-missing"]
    if any(m == "heading" or m.startswith("heading:") for m in missing):  # the guesser adds how to map it
        return (
            "warning",
            f"no vehicle signals found (missing: {', '.join(missing[:4])}{', ...' if len(missing) > 4 else ''})",
        )
    return None


# issue codes that say what a log lacks or how its clocks were read, not that it is damaged
_NOT_DAMAGE = ("signal-missing", "no-messages", "stamp-timebase")


def issue_counts(log: MissionLog) -> tuple[int, int]:
    """(issues that say the log is damaged, every issue): the note counts the first, the Logs page shows both."""
    return sum(1 for i in log.issues if i.code not in _NOT_DAMAGE), len(log.issues)


def note_ui(name: str, log: MissionLog) -> None:
    """``log_note`` of a log as one st.info / st.warning line (nothing for a clean log)."""
    note = log_note(log)
    if note is not None:
        (st.info if note[0] == "info" else st.warning)(f"{name}: {note[1]}")


def own_run(log: MissionLog) -> bool:
    """True for a run recorded by uuvlab's own vehicle code (its controller config is in the log).

    Only beside those do the paper's figure numbers and Table 6 figures mean something; a
    foreign log (another vehicle, a topic map) gets no paper-specific caption.
    """
    return log.controller_config() is not None


def default_settings(path: str) -> ScoreSettings:
    """The scoring settings ``uuvlab score PATH`` would use (campaign.toml beside the log included)."""
    from uuvlab.campaign.plan import plan_campaign

    return plan_campaign([path])[0].settings


@st.cache_resource(show_spinner="Scoring...", max_entries=32)
def _score(path: str, sha: str, map_text: str, window_json: str) -> RunScore:
    from dataclasses import replace

    from uuvlab.metrics.score import score_run
    from uuvlab.metrics.windows import Window

    settings = default_settings(path)
    if window_json:
        settings = replace(settings, window=Window.from_dict(json.loads(window_json)))
    return score_run(_load_log(path, sha, map_text), settings=settings)


def load_score(entry: LogEntry, window: Window | None = None) -> RunScore:
    """``score_run`` of a library log with the settings of ``uuvlab score`` (window overridable)."""
    wj = json.dumps(window.to_dict(), sort_keys=True) if window is not None else ""
    return _score(entry.path, entry.sha256, _map_text(workspace(), entry.sha256), wj)


@st.cache_resource(show_spinner="Replaying through the onboard code...", max_entries=16)
def _replay(path: str, sha: str, map_text: str, overrides_json: str) -> ReplayResult:
    from uuvlab.replay.api import replay

    overrides = json.loads(overrides_json) or None
    return replay(_load_log(path, sha, map_text), overrides=overrides)


def load_replay(entry: LogEntry, overrides: dict[str, Any] | None = None) -> ReplayResult:
    """``uuvlab.replay.replay`` of a library log (with what-if overrides)."""
    return _replay(
        entry.path, entry.sha256, _map_text(workspace(), entry.sha256), json.dumps(overrides or {}, sort_keys=True)
    )


# --- selection ----------------------------------------------------------------------


def request_log(sha: str) -> None:
    """Make ``sha`` the selected log from the next run on (safe after the sidebar was drawn)."""
    st.session_state[NEXT_LOG] = sha


def log_picker_ui() -> LogEntry | None:
    """The sidebar's log selector: returns the library entry the user picked (or None)."""
    ws = workspace()
    entries = ws.entries()
    by_sha = {e.sha256: e for e in entries}
    if NEXT_LOG in st.session_state:
        want = st.session_state.pop(NEXT_LOG)
        if want in by_sha:
            st.session_state[LOG_KEY] = want
    if not entries:
        st.sidebar.info("The library is empty: upload a log on the Logs page.")
        return None
    if st.session_state.get(LOG_KEY) not in by_sha:
        st.session_state[LOG_KEY] = entries[0].sha256
    labels = picker_labels(entries)
    sha = st.sidebar.selectbox(
        "Log",
        list(by_sha),
        key=LOG_KEY,
        format_func=lambda s: labels[s],
        help="Every dataset and every earlier upload (the library).",
    )
    e = by_sha.get(sha)
    if e is not None:
        st.sidebar.caption(f"{e.source}: `{_shown_path(e)}`  \nsha256 {e.sha256[:16]}…")
    return e


def picker_labels(entries: list[LogEntry]) -> dict[str, str]:
    """sha256 -> the label the sidebar shows; labels are unique (Streamlit tells options apart by label).

    Two logs of the same name (e.g. ``wrong_rmw_test`` in an mcap and a sqlite3
    folder) get their short digest appended.
    """
    short = {e.sha256: _short(e) for e in entries}
    counts: dict[str, int] = {}
    for label in short.values():
        counts[label] = counts.get(label, 0) + 1
    return {sha: (f"{label} ({sha[:8]})" if counts[label] > 1 else label) for sha, label in short.items()}


def _short(e: LogEntry) -> str:
    p = _shown_path(e)
    return f"{p}" if e.source == "dataset" else f"upload: {e.name}"


def _shown_path(e: LogEntry) -> str:
    if e.source != "dataset":
        return e.name
    try:
        return str(Path(e.path).resolve().relative_to(datasets_root().resolve().parent))
    except ValueError:
        return e.name


def selected_entry() -> LogEntry | None:
    """The entry picked in the sidebar during this run."""
    sha = st.session_state.get(LOG_KEY)
    if not sha:
        return None
    try:
        return workspace().get(sha)
    except UuvlabError:
        return None


def time_range_ui(duration_s: float, key: str) -> tuple[float, float]:
    """A time-range slider (seconds from the log's start) that every plot of the page follows."""
    end = max(float(duration_s), 0.1)  # bounded by the log's duration (meta.duration_s), never past it
    step = 0.1 if end <= 600 else 1.0
    t0, t1 = st.slider("Time range (s): every plot follows", 0.0, end, (0.0, end), step=step, key=key)
    return float(t0), float(t1)


def fmt3(value: Any) -> str:
    """A figure as ``uuvlab score`` prints it (3 decimals, '-' for none)."""
    return fmt_value(value, 3)


def show_error(err: BaseException, what: str) -> None:
    """An error as one line on the page (never a traceback; see ``show_failure``)."""
    show_failure(failure_of(err), what)


def page_link(name: str, label: str) -> None:
    """A link to another page of the app (when it is registered)."""
    page = PAGES.get(name)
    if page is not None:
        st.page_link(page, label=label)


def issue_rows(log: MissionLog) -> list[dict[str, str]]:
    """The log's issues as table rows."""
    return [{"code": i.code, "topic": i.topic or "", "message": i.message} for i in log.issues]
