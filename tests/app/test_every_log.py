"""Every log the library can hold, on every page: the page or one line, never an exception (issue 12, D14).

The logs: every public log of ``tests/data/public-logs`` (each .bag / .mcap /
.db3 / .BIN / .tlog file, and each ROS 2 bag folder), every damaged case of
``tests/data/hostile`` (each entry, and the one file of a one-file folder),
and a valid ROS 1 bag that holds no messages (rosbag.js ``fixtures/no-messages.bag``
rebuilt: it is not among the shared files). They are registered into a private
workspace through ``Workspace.register`` (uploading hundreds of files through
the widget would be slow) and picked one by one in the sidebar.

The Logs page is run on every one of them; Mission, Replay and Campaign on a
representative subset of each kind (empty, without vehicle signals, damaged
but opening with issues, failing to open, a clean one), chosen from what the
Logs page found, since they read the same cached log. The tests assert the page
itself: they pass whatever the log readers do with a hostile input (a reader
that still crashes shows as one "internal error, please report" line).

The process's address space is capped while these run (``RLIMIT_AS``, see
``_bounded_memory``): a reader that would allocate by a damaged size field
(tens of GiB) gets a MemoryError, shown as one line, instead of exhausting the
shared machine.
"""

from __future__ import annotations

import os
import resource
import shutil
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from streamlit.testing.v1 import AppTest

from tests.logs.paths import HOSTILE, PUBLIC
from uuvlab.workspace import LogEntry, Workspace

from .conftest import APP

#: the dashboard over every public and hostile log: minutes, whatever the machine
pytestmark = pytest.mark.slow

LOG_ENDINGS = (".bag", ".mcap", ".db3", ".bin", ".tlog", ".zip")
STORAGE_ENDINGS = (".db3", ".mcap", ".db3.zstd", ".mcap.zstd")


def no_messages_bag(path: Path) -> Path:
    """A valid ROS 1 bag without a connection, chunk or message (as rosbag.js ``fixtures/no-messages.bag``)."""

    def field(name: str, value: bytes) -> bytes:
        body = name.encode() + b"=" + value
        return struct.pack("<I", len(body)) + body

    magic = b"#ROSBAG V2.0\n"
    index_pos = len(magic) + 4096  # the bag header record is padded to 4096 bytes; the (empty) index follows
    header = (
        field("op", b"\x03")
        + field("index_pos", struct.pack("<Q", index_pos))
        + field("conn_count", struct.pack("<I", 0))
        + field("chunk_count", struct.pack("<I", 0))
    )
    pad = 4096 - (4 + len(header) + 4)
    path.write_bytes(magic + struct.pack("<I", len(header)) + header + struct.pack("<I", pad) + b" " * pad)
    return path


def _is_bag_folder(p: Path) -> bool:
    """metadata.yaml, or storage files without one; the conformance suite's folders are sets of single files."""
    if p.is_relative_to(PUBLIC / "mcap-conformance"):
        return False
    return (p / "metadata.yaml").is_file() or any(f.name.lower().endswith(STORAGE_ENDINGS) for f in p.iterdir())


def public_logs() -> list[Path]:
    """Every log file of the public logs and every ROS 2 bag folder, but of the MCAP conformance
    suite two variants per record kind: its barest and its fullest layout.

    The suite's 416 variants differ only in how the records are laid out (chunked, indexed, padded,
    with or without summary), which the reader's own test checks file by file against the expected
    records (tests/logs/test_mcap_conformance.py); through the dashboard they cost three quarters of
    this module's time and, on a busy machine, took its fixture past the test timeout.
    """
    out = []
    for dirpath, dirnames, filenames in os.walk(PUBLIC):
        d = Path(dirpath)
        if d != PUBLIC and _is_bag_folder(d):
            out.append(d)
        found = sorted((f for f in filenames if f.lower().endswith(LOG_ENDINGS)), key=lambda f: (len(f), f))
        if d.is_relative_to(PUBLIC / "mcap-conformance") and len(found) > 2:
            found = [found[0], found[-1]]
        out += [d / f for f in found]
        dirnames.sort()
    return sorted(out)


def hostile_logs() -> list[Path]:
    """Every damaged case (a file, or a folder: a ROS 2 bag), and the one file of a one-file folder."""
    out = []
    for p in sorted(HOSTILE.iterdir()):
        if p.name.lower().startswith("readme"):
            continue
        out.append(p)
        kids = sorted(p.iterdir()) if p.is_dir() else []
        if len(kids) == 1:
            out.append(kids[0])
    return out


@pytest.fixture(scope="module")
def _bounded_memory() -> Iterator[None]:
    """Cap this process's address space at its size now + 6 GiB while the module runs (restored after)."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    vm = _vm_size()
    cap = vm + (6 << 30)
    if vm and (hard == resource.RLIM_INFINITY or cap < hard):
        resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def _vm_size() -> int:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


@dataclass
class Seen:
    """What the Logs page showed for one library log."""

    entry: LogEntry
    opened: bool  # the summary (format, topics...) was drawn
    errors: list[str]
    infos: list[str]
    warnings: list[str]
    messages: int | None  # the log's message count, when opened
    issues: int | None

    @property
    def kind(self) -> str:
        """unreadable / empty / foreign (no vehicle signals) / damaged (read with issues) / clean."""
        if not self.opened:
            return "unreadable"
        if self.messages == 0:
            return "empty"
        if any(": no vehicle signals found" in w for w in self.warnings):
            return "foreign"
        return "damaged" if any(": read with " in w for w in self.warnings) else "clean"


@pytest.fixture(scope="module")
def library(tmp_path_factory, _bounded_memory) -> Iterator[tuple[Path, list[LogEntry]]]:
    """A private workspace holding every public and hostile log (and the empty bag), no datasets."""
    root = tmp_path_factory.mktemp("every-log")
    env = {
        "UUVLAB_WORKSPACE": str(root / "ws"),
        "UUVLAB_CACHE_DIR": str(root / "cache"),
        "UUVLAB_DATASETS": str(root / "no-datasets"),
    }
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    ws = Workspace(root / "ws")
    for p in [*public_logs(), *hostile_logs(), no_messages_bag(root / "no-messages.bag")]:
        ws.register(p)
    try:
        yield root, ws.entries()
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _app() -> AppTest:
    at = AppTest.from_file(str(APP), default_timeout=180)
    at.run()
    assert not at.exception
    return at


def _pick(at: AppTest, entry: LogEntry) -> None:
    at.sidebar.selectbox(key="log_sha").set_value(entry.sha256).run()
    assert not at.exception, f"{entry.path}: {at.exception}"


def _check_one_line(at: AppTest, what: str) -> None:
    """Every message of the page is one line, none a traceback."""
    for e in [*at.error, *at.warning, *at.info]:
        assert "\n" not in str(e.value) and "Traceback" not in str(e.value), f"{what}: {e.value}"


def _seen(at: AppTest, entry: LogEntry) -> Seen:
    metrics = {m.label: m.value for m in at.metric}
    return Seen(
        entry=entry,
        opened="format" in metrics,
        errors=[str(e.value) for e in at.error],
        infos=[str(e.value) for e in at.info],
        warnings=[str(e.value) for e in at.warning],
        messages=int(metrics["messages"]) if "messages" in metrics else None,
        issues=int(metrics["issues"]) if "issues" in metrics else None,
    )


@pytest.fixture(scope="module")
def logs_page(library) -> dict[str, Seen]:
    """The Logs page run on every log of the library: what it showed, by sha256."""
    _, entries = library
    at = _app()
    out = {}
    for entry in entries:
        _pick(at, entry)
        _check_one_line(at, entry.path)
        seen = out[entry.sha256] = _seen(at, entry)
        if seen.opened:  # the log picked is the log shown (two logs of one name are told apart)
            assert any(f"sha256 `{entry.sha256}`" in str(c.value) for c in at.caption), entry.path
    return out


def test_library_holds_every_public_and_hostile_log(library):
    _, entries = library
    paths = {Path(e.path) for e in entries}
    assert len(public_logs()) > 100 and any(p.suffix == ".mcap" for p in paths)
    # one entry per content: the same bytes under two paths are one log of the library
    assert len(entries) == len({e.sha256 for e in entries}) >= len(public_logs()) // 2
    assert any(str(p).startswith(str(HOSTILE)) for p in paths)


def test_logs_page_every_log_shows_its_details_or_one_line(logs_page):
    for seen in logs_page.values():
        name = seen.entry.name
        if not seen.opened:
            assert seen.errors and seen.errors[0].startswith(f"{name} cannot be read: "), seen
        elif seen.messages == 0:
            assert f"{name}: the log holds no messages: nothing to show, score or replay" in seen.infos, seen
        elif seen.kind in ("foreign", "damaged"):
            assert seen.issues, seen  # the note sums up the issues listed below it
    kinds = {s.kind for s in logs_page.values()}
    assert {"unreadable", "empty", "foreign", "clean"} <= kinds, kinds


def test_logs_page_the_empty_bag_is_a_message_not_a_keyerror(logs_page):
    seen = next(s for s in logs_page.values() if s.entry.name == "no-messages.bag")
    assert seen.opened and seen.messages == 0 and not seen.errors
    assert seen.infos == ["no-messages.bag: the log holds no messages: nothing to show, score or replay"]


def _subset(logs_page: dict[str, Seen]) -> list[Seen]:
    """Up to two logs of each kind (unreadable: one internal error, one uuvlab error, if both occur)."""
    by_kind: dict[str, list[Seen]] = {}
    for s in logs_page.values():
        by_kind.setdefault(s.kind, []).append(s)
    out = [s for s in logs_page.values() if s.entry.name in ("no-messages.bag", "test.bag")]
    bad = by_kind.get("unreadable", [])
    internal = [s for s in bad if "internal error" in s.errors[0]]
    expected = [s for s in bad if "internal error" not in s.errors[0]]
    out += internal[:1] + expected[:1]
    hostile = [s for s in bad if str(HOSTILE) in s.entry.path]
    out += hostile[:1]
    for kind in ("empty", "foreign", "damaged", "clean"):
        out += by_kind.get(kind, [])[:2]
    uniq = {s.entry.sha256: s for s in out}
    return list(uniq.values())


@pytest.mark.parametrize(("page", "what"), [("mission", "cannot be scored"), ("replay", "cannot be replayed")])
def test_mission_and_replay_pages_show_the_run_or_one_line(logs_page, page, what):
    at = _app()
    at.switch_page(f"views/{page}.py").run()
    subset = _subset(logs_page)
    assert {s.kind for s in subset} >= {"unreadable", "empty", "foreign"}
    for seen in subset:
        _pick(at, seen.entry)  # the sidebar is on every page: the page is run again with the log picked
        _check_one_line(at, seen.entry.path)
        name = seen.entry.name
        errors = [str(e.value) for e in at.error]
        drawn = bool(at.get("plotly_chart"))
        assert drawn or any(e.startswith(f"{name} {what}: ") for e in errors), (seen, errors)
        if seen.kind == "unreadable":
            assert errors and errors[0] == seen.errors[0].replace("cannot be read", what), (seen, errors)
        elif seen.kind == "empty":
            assert f"{name}: the log holds no messages: nothing to show, score or replay" in [i.value for i in at.info]
        elif seen.kind == "foreign":
            assert any(": no vehicle signals found" in w.value for w in at.warning), seen


def test_campaign_page_scores_every_kind_and_opens_a_failed_run(library, logs_page, tmp_path):
    folder = tmp_path / "mixed"
    folder.mkdir()
    for seen in _subset(logs_page):
        src = Path(seen.entry.path)
        dest = folder / f"{seen.kind}-{seen.entry.sha256[:8]}-{src.name}"
        (shutil.copytree if src.is_dir() else shutil.copy2)(src, dest)
    at = _app()
    at.switch_page("views/campaign.py").run()
    assert not at.exception
    at.multiselect(key="camp_folders").set_value([])
    at.text_input(key="camp_extra").set_value(str(folder))
    at.button(key="camp_go").click().run()
    assert not at.exception, at.exception
    _check_one_line(at, str(folder))
    board = next(d.value for d in at.dataframe if "result" in getattr(d.value, "columns", []))
    board = getattr(board, "data", board)
    assert len(board) >= 3 and "ERROR" in set(board["result"])
    assert any("could not be scored" in str(w.value) for w in at.warning)
    failed = board.loc[board["result"] == "ERROR", "file"].iloc[0]  # outside datasets/: the path as given
    at.selectbox(key="camp_open_pick").set_value(str(failed))
    at.button(key="camp_open").click().run()
    assert not at.exception, at.exception
    # a run that failed for want of a target (a heading-only log) opens with the target input and a note
    no_target = any("no target heading in the log" in str(i.value) for i in at.info)
    assert no_target or (at.error and "cannot be scored: " in at.error[0].value)


def test_an_unexpected_error_is_one_line_with_details(library, tmp_path, monkeypatch):
    """A reader bug (here: open_log raising KeyError) is "internal error, please report", never a traceback."""
    import uuvlab.logs.open

    from .conftest import DATASETS

    bag = tmp_path / "case-1.bag"  # a path of its own: not in the page's cache of opened logs
    shutil.copy2(DATASETS / "paper" / "case-1.bag", bag)
    entry = Workspace(os.environ["UUVLAB_WORKSPACE"]).register(bag)

    def broken(*args, **kwargs):
        raise KeyError("None of ['topic'] are in the columns")

    monkeypatch.setattr(uuvlab.logs.open, "open_log", broken)
    at = _app()
    for page, what in (("logs", "cannot be read"), ("mission", "cannot be scored"), ("replay", "cannot be replayed")):
        at.switch_page(f"views/{page}.py").run()
        _pick(at, entry)
        _check_one_line(at, page)
        assert at.error[0].value.startswith(f"case-1.bag {what}: internal error, please report (KeyError: ")
        details = [x for x in at.expander if x.label == "Details for the report"]
        assert details and "Traceback" in details[0].code[0].value


def test_several_uploads_each_report_their_own_outcome(workspace_env, tmp_path, monkeypatch):
    """Dropped at once: a good bag, an empty one, a broken one (and a refused zip): one line each, kept across reruns."""
    from .conftest import DATASETS

    monkeypatch.setenv("UUVLAB_DATASETS", str(tmp_path / "no-datasets"))  # an empty library: every upload is new
    files = [
        ("case-1.bag", (DATASETS / "paper" / "case-1.bag").read_bytes()),
        ("no-messages.bag", no_messages_bag(tmp_path / "no-messages.bag").read_bytes()),
        ("broken.bag", b"#ROSBAG V2.0\nthis is no bag"),
    ]
    zipped = HOSTILE / "R12-zip-encrypted-flag" / "encrypted-flag.zip"
    if zipped.is_file():
        files.append((zipped.name, zipped.read_bytes()))
    at = _app()
    at.file_uploader(key="uploads").set_value([(n, b, "application/octet-stream") for n, b in files]).run()
    assert not at.exception, at.exception
    _check_one_line(at, "uploads")
    assert [s.value for s in at.success] == ["case-1.bag: added to the library."]
    assert "no-messages.bag: added to the library; the log holds no messages: nothing to show, score or replay." in [
        w.value for w in at.warning
    ]
    lines = [str(m.value) for m in [*at.success, *at.info, *at.warning, *at.error]]
    for name, _ in files:
        assert sum(line.startswith(name) or f" {name}" in line for line in lines) >= 1, (name, lines)
    assert any(e.value.startswith("broken.bag is not a readable log: ") for e in at.error)
    if zipped.is_file():
        assert any(zipped.name in e.value for e in at.error)
    uploads = Workspace(workspace_env).entries()
    names = {e.name for e in uploads}
    assert "broken.bag" not in names and zipped.name not in names  # what cannot be opened is not kept
    # the empty bag was kept and is shown with its note; picking it again shows the same line
    empty = next(e for e in uploads if e.name == "no-messages.bag")
    _pick(at, empty)
    assert "no-messages.bag: the log holds no messages: nothing to show, score or replay" in [i.value for i in at.info]
    at.button(key=f"remove_{empty.sha256}").click().run()  # and it can be taken out of the library again
    assert not at.exception
    assert "no-messages.bag" not in {e.name for e in Workspace(workspace_env).entries()}
    assert not (workspace_env / "logs" / empty.sha256).exists()


def test_an_unreadable_library_index_is_one_line_on_every_page(workspace_env, tmp_path, monkeypatch):
    monkeypatch.setenv("UUVLAB_DATASETS", str(tmp_path / "no-datasets"))
    workspace_env.mkdir(parents=True)
    (workspace_env / "index.json").write_text("{not json")
    at = _app()
    for page in ("logs", "mission", "replay", "campaign"):
        at.switch_page(f"views/{page}.py").run()
        assert not at.exception, (page, at.exception)
        _check_one_line(at, page)
        assert any(e.value.startswith("Library: ") and "library index unreadable" in e.value for e in at.error), page
