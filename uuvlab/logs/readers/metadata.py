"""A rosbag2 bag's ``metadata.yaml``: loaded with limits, checked field by field, its paths kept inside the bag.

The file is an input like any other, so it is read as hostile:

- at most ``MAX_BYTES`` (a real bag's metadata is a few KB per topic);
- YAML anchors and aliases are refused (rosbag2 never writes them; they make
  alias bombs), and so is nesting deeper than ``MAX_DEPTH``, both while the
  document is composed, before any Python object is built;
- the fields uuvlab reads (``relative_file_paths``, and per entry of
  ``topics_with_message_count`` its ``message_count`` and the ``name`` and
  ``serialization_format`` of its ``topic_metadata``) must have the types
  and ranges rosbag2 writes; everything else in the file is not looked at;
- every path the metadata names must resolve (symbolic links included)
  inside the bag's folder.

Anything else is a one-line ``LogFormatError`` naming the file and the field.

ruamel's pure-Python parser costs ~50 ms for a ten-topic bag, the largest
part of opening one. The metadata rosbag2 writes is a tiny part of YAML:
block and flow collections of plain words, whole numbers, ``true`` /
``false`` / ``null`` and single-quoted text, in ASCII. A file made only of
that (``_plain_subset``: every character from a short list, then every
event of libyaml's C parser checked) reads the same under YAML 1.1 and 1.2,
and is built from libyaml's events by those rules; anything else, and
anything libyaml refuses, is read by ruamel as before (its errors and
refusals are the ones reported).
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ruamel.yaml import YAML
from ruamel.yaml.composer import Composer
from ruamel.yaml.error import YAMLError
from ruamel.yaml.events import AliasEvent

from ..errors import LogFormatError

try:  # libyaml's C parser, when PyYAML was built with it (only its events are used)
    import yaml as _pyyaml

    _CLOADER: Any = _pyyaml.CSafeLoader if getattr(_pyyaml, "__with_libyaml__", False) else None
except ImportError:
    _CLOADER = None

MAX_BYTES = 4 << 20
MAX_DEPTH = 32
#: message counts are uint64 in rosbag2, int64 everywhere uuvlab stores them
MAX_COUNT = (1 << 63) - 1
MAX_PATH_CHARS = 4096
SECTION = "rosbag2_bagfile_information"


@dataclass(frozen=True)
class TopicEntry:
    """One entry of ``topics_with_message_count``: the fields uuvlab reads."""

    name: str | None
    serialization_format: str | None
    message_count: int
    #: the topic's message type as the metadata states it (None: absent or not a text)
    type: str | None = None


@dataclass(frozen=True)
class BagMetadata:
    """What uuvlab reads of a metadata.yaml, checked."""

    path: Path
    #: None: the field is absent or null
    relative_file_paths: tuple[str, ...] | None
    topics: tuple[TopicEntry, ...]
    #: starting_time and duration in ns as stated (None: absent or not a whole number >= 0); shown only
    start_ns: int | None = None
    duration_ns: int | None = None


class _Refused(Exception):
    """A YAML construct refused while composing (alias, anchor, depth)."""


class _LimitedComposer(Composer):
    """ruamel's composer, refusing aliases, anchors and deep nesting before it builds the node."""

    _nesting = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        """Compose one node after checking it (the composer recurses through here)."""
        event = self.parser.peek_event()
        line = event.start_mark.line + 1 if event.start_mark is not None else 0
        if self.parser.check_event(AliasEvent):
            raise _Refused(f"YAML alias *{_cut(str(event.anchor), 40)} at line {line} (rosbag2 writes no aliases)")
        if getattr(event, "anchor", None) is not None:
            raise _Refused(f"YAML anchor &{_cut(str(event.anchor), 40)} at line {line} (rosbag2 writes no anchors)")
        self._nesting += 1
        if self._nesting > MAX_DEPTH:
            raise _Refused(f"YAML nested deeper than {MAX_DEPTH} levels at line {line}")
        try:
            return super().compose_node(parent, index)
        finally:
            self._nesting -= 1


def _read_text(mfile: Path) -> str:
    try:
        with mfile.open("rb") as f:
            data = f.read(MAX_BYTES + 1)
    except OSError as err:
        raise LogFormatError(mfile, f"metadata.yaml cannot be read: {err.strerror or err}") from err
    if len(data) > MAX_BYTES:
        raise LogFormatError(mfile, f"metadata.yaml is larger than {MAX_BYTES >> 20} MiB: not a rosbag2 metadata file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise LogFormatError(mfile, f"metadata.yaml is not UTF-8 text (byte {err.start})") from err


#: every character a file read by ``_plain_subset`` may hold: no tab, CR, unicode line break, quote
#: escape, tag, anchor, alias, directive or block scalar can appear
_SUBSET_TEXT = re.compile(r"[A-Za-z0-9_/.:' \n\[\]{},#-]*")
_INT = re.compile(r"0|-?[1-9][0-9]*")
#: text in both versions: a word starting with a letter, "_" or "/", or digits, "-" and a letter (a split
#: file's name: no number, date or sexagesimal form of either version has a letter right after a "-")
_WORD = re.compile(r"[A-Za-z_/][A-Za-z0-9_/.-]*|[0-9]+-[A-Za-z][A-Za-z0-9_/.-]*")
#: plain words YAML 1.1 or 1.2 reads as a boolean or null (only the three spelt alike in both are taken)
_SPECIAL = {w for b in ("yes", "no", "on", "off", "true", "false", "null", "y", "n") for w in (b, b.title(), b.upper())}
_SAME_IN_BOTH: dict[str, object] = {"true": True, "false": False, "null": None, "": None}


class _Unsure(Exception):
    """Internal: the document is not in the subset YAML 1.1 and 1.2 read alike: ruamel reads it."""


def _plain_subset(text: str) -> object:
    """The document built from libyaml's events when it is in the subset (see the module docstring)."""
    if _CLOADER is None or not _SUBSET_TEXT.fullmatch(text):
        raise _Unsure
    try:
        events = iter(_pyyaml.parse(text, Loader=_CLOADER))
        kinds = [type(next(events)).__name__ for _ in range(2)]
        if kinds != ["StreamStartEvent", "DocumentStartEvent"]:
            raise _Unsure
        doc = _subset_node(events, next(events), 1)
        if [type(e).__name__ for e in events] != ["DocumentEndEvent", "StreamEndEvent"]:
            raise _Unsure
    except (_pyyaml.YAMLError, StopIteration) as err:  # StopIteration: an event stream cut short
        raise _Unsure from err
    return doc


def _subset_node(events: Iterator[Any], ev: Any, depth: int) -> object:
    kind = type(ev).__name__
    if depth > MAX_DEPTH or getattr(ev, "anchor", None) is not None or getattr(ev, "tag", None) is not None:
        raise _Unsure
    if kind == "ScalarEvent":
        return _subset_scalar(ev)
    if kind == "SequenceStartEvent":
        items = []
        while type(item := next(events)).__name__ != "SequenceEndEvent":
            items.append(_subset_node(events, item, depth + 1))
        return items
    if kind != "MappingStartEvent":
        raise _Unsure
    out: dict[object, object] = {}
    while type(key_ev := next(events)).__name__ != "MappingEndEvent":
        key = _subset_node(events, key_ev, depth + 1)
        if type(key_ev).__name__ != "ScalarEvent" or key in out:  # ruamel refuses a repeated key
            raise _Unsure
        out[key] = _subset_node(events, next(events), depth + 1)
    return out


def _subset_scalar(ev: Any) -> object:
    value: str = ev.value
    if ev.style == "'":
        return value
    if ev.style not in (None, ""):
        raise _Unsure
    if value in _SAME_IN_BOTH:
        return _SAME_IN_BOTH[value]
    if _INT.fullmatch(value):
        return int(value)
    if _WORD.fullmatch(value) and value not in _SPECIAL:
        return value
    raise _Unsure


def _parse(mfile: Path, text: str) -> object:
    try:
        return _plain_subset(text)
    except _Unsure:
        pass
    yaml = YAML(typ="safe", pure=True)
    yaml.Composer = _LimitedComposer
    try:
        return yaml.load(text)
    except _Refused as err:
        raise LogFormatError(mfile, f"refused: {err}") from err
    except (YAMLError, RecursionError, ValueError, TypeError, OverflowError) as err:
        # the safe constructor raises ValueError & co. on some malformed scalars (dates, base64)
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise LogFormatError(mfile, f"metadata.yaml is not valid YAML: {_cut(first, 160)}") from err


def load_metadata(mfile: Path) -> BagMetadata:
    """Read and check one metadata.yaml (see the module docstring for the limits)."""
    doc = _parse(mfile, _read_text(mfile))
    info = doc.get(SECTION) if isinstance(doc, dict) else None
    if not isinstance(info, dict):
        raise LogFormatError(mfile, f"metadata.yaml has no {SECTION} section")
    start = _ns(info.get("starting_time"), "nanoseconds_since_epoch")
    duration = _ns(info.get("duration"), "nanoseconds")
    return BagMetadata(
        mfile, _paths(mfile, info.get("relative_file_paths")), tuple(_topics(mfile, info)), start, duration
    )


def _ns(value: object, key: str) -> int | None:
    """``value[key]`` when it is a whole number of ns in range (inspect shows it; nothing relies on it)."""
    ns = value.get(key) if isinstance(value, dict) else None
    return ns if type(ns) is int and 0 <= ns <= MAX_COUNT else None


def _paths(mfile: Path, value: object) -> tuple[str, ...] | None:
    if value is None:
        return None
    if not isinstance(value, list):
        raise _field_error(mfile, "relative_file_paths", value, "a list of file names")
    for i, v in enumerate(value):
        if not isinstance(v, str) or not v or "\x00" in v or len(v) > MAX_PATH_CHARS:
            raise _field_error(mfile, f"relative_file_paths[{i}]", v, "a file name")
    return tuple(value)


def _topics(mfile: Path, info: dict[Any, Any]) -> Iterator[TopicEntry]:
    entries = info.get("topics_with_message_count")
    if entries is None:
        return
    field = "topics_with_message_count"
    if not isinstance(entries, list):
        raise _field_error(mfile, field, entries, "a list of topics")
    for i, e in enumerate(entries):
        where = f"{field}[{i}]"
        if not isinstance(e, dict):
            raise _field_error(mfile, where, e, "a mapping (message_count, topic_metadata)")
        count = e.get("message_count")
        if count is not None and (type(count) is not int or not 0 <= count <= MAX_COUNT):
            raise _field_error(mfile, f"{where}.message_count", count, "a whole number >= 0")
        tm = e.get("topic_metadata")
        if tm is None:
            tm = {}
        elif not isinstance(tm, dict):
            raise _field_error(mfile, f"{where}.topic_metadata", tm, "a mapping (name, type, ...)")
        texts = []
        for key in ("name", "serialization_format"):
            v = tm.get(key)
            if v is not None and not isinstance(v, str):
                raise _field_error(mfile, f"{where}.topic_metadata.{key}", v, "a text")
            texts.append(v)
        typ = tm.get("type")
        yield TopicEntry(texts[0], texts[1], count or 0, typ if isinstance(typ, str) else None)


def confine(folder: Path, mfile: Path, names: tuple[str, ...]) -> list[Path]:
    """The files ``names`` (relative_file_paths) in ``folder``; an escaping one raises LogFormatError.

    A name must be relative and resolve, symbolic links followed, inside the
    folder; nothing is opened here.
    """
    root = _resolved(folder, mfile)
    out: list[Path] = []
    for i, name in enumerate(names):
        where = f"relative_file_paths[{i}] {_cut(repr(name), 300)}"
        if Path(name).is_absolute() or name.startswith("\\") or (len(name) > 1 and name[1] == ":"):
            raise LogFormatError(mfile, f"{where} is an absolute path: a bag's files must be inside its folder")
        target = _resolved(folder / name, mfile)
        if target != root and not target.is_relative_to(root):
            raise LogFormatError(mfile, f"{where} resolves outside the bag's folder: refused")
        out.append(folder / name)
    return out


def check_folder(folder: Path) -> tuple[BagMetadata, list[Path]]:
    """Load ``folder/metadata.yaml``, checking that it and every file it names are inside ``folder``.

    Returns the metadata and the paths of the files it names (which may not exist).
    """
    mfile = folder / "metadata.yaml"
    if not _resolved(mfile, mfile).is_relative_to(_resolved(folder, mfile)):
        raise LogFormatError(mfile, "metadata.yaml is a link to outside the bag's folder: refused")
    meta = load_metadata(mfile)
    return meta, confine(folder, mfile, meta.relative_file_paths or ())


def _resolved(p: Path, mfile: Path) -> Path:
    try:
        return p.resolve()
    except (OSError, RuntimeError) as err:  # a link loop is RuntimeError before Python 3.13
        raise LogFormatError(mfile, f"{_show_text(str(p))} cannot be resolved: {err}") from err


def _field_error(mfile: Path, field: str, value: object, want: str) -> LogFormatError:
    return LogFormatError(mfile, f"{field} is {_show(value)}, not {want}")


def _show(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, str):
        return _show_text(value)
    if isinstance(value, (list, dict)):
        return f"a {'list' if isinstance(value, list) else 'mapping'} of {len(value)}"
    return f"{_cut(repr(value), 40)} ({type(value).__name__})"


def _show_text(text: object) -> str:
    return _cut(repr(str(text)), 60)


def _cut(text: str, n: int) -> str:
    return text if len(text) <= n else text[: n - 3] + "..."
