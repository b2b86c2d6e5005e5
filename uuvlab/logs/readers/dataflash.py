"""ArduPilot DataFlash logs (``.BIN``): pymavlink's DFReader, records on ``TimeUS``.

DataFlash has no checksums: a damaged record header is found (pymavlink skips
to the next ``0xA3 0x95``, counted here as ``bad-data``), a damaged value is
not. Times: ``TimeUS`` (microseconds since boot) as both stamp and log time,
shifted onto the wall clock when the log has a GPS fix (``GPS.GWk``/``GMS``);
records without ``TimeUS`` take the previous record's time.
"""

from __future__ import annotations

import functools
import math
import struct
import types
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from ..ardusub import DERIVED
from ..errors import LogCorruptError, LogFormatError
from ..issues import LogIssue
from .ardupilot import MAX_JUMP_NS, MAX_TIME_NS, Record, Schema, Source, as_rawlog
from .base import RawLog

#: the records that define the others; not messages of their own
_SCHEMA_TYPES = frozenset({"FMT", "FMTU", "UNIT", "MULT"})
_TEXT_CHARS = frozenset("nNZ")
#: GPS week 0 began 1980-01-06 (UNIX 315964800 s); GPS time runs 18 s ahead of UTC (since 2017)
_GPS_EPOCH_S = 315_964_800
_GPS_LEAP_S = 18
#: a GPS time past 2100-01-01 is not a wall clock a log is shifted onto
_WALL_MAX_MS = 4_102_444_800_000


def _quiet(*args: object, **kwargs: object) -> None:
    """pymavlink's DFReader prints its findings; here they become issues instead."""


#: the name given to a message type whose FMT record is damaged (its records are skipped)
DAMAGED = "DAMAGED_FMT_"
#: every DataFlash record opens with 0xA3 0x95 and its type byte; an FMT's Length counts them
RECORD_HEADER_BYTES = 3


def _tolerant_format(base: Any) -> Any:
    """A subclass of pymavlink's DFFormat that accepts a damaged FMT record instead of failing the whole log.

    Both of pymavlink's indexers raise on a format character they do not know
    (one flipped byte in one of ~150 FMT records); the type is named
    ``DAMAGED_FMT_<id>`` instead, with no fields, so its records are skipped.
    A Length that disagrees with the format's own size is damage too: the indexer
    steps through the file by it, and a Length of 0 never steps (it looped until the
    memory was gone). Such a type is damaged, stepped over by its format's size.
    """

    class TolerantFormat(base):  # type: ignore[misc]  # pymavlink is untyped
        def __init__(self, ftype: int, name: str, flen: int, fmt: str, columns: str, oldfmt: object = None) -> None:
            try:
                super().__init__(ftype, name, flen, fmt, columns, oldfmt)
            except Exception:  # noqa: BLE001 - pymavlink raises a bare Exception for an unknown format character
                super().__init__(ftype, f"{DAMAGED}{ftype}", flen, "B" * max(int(flen) - 3, 0), "", oldfmt)
            size = RECORD_HEADER_BYTES + struct.calcsize(self.msg_struct)
            if int(flen) != size:
                super().__init__(ftype, f"{DAMAGED}{ftype}", size, "B" * (size - RECORD_HEADER_BYTES), "", oldfmt)

        def set_unit_ids(self, unit_ids: str, unit_lookup: object) -> None:
            try:  # a damaged FMTU (or one naming a damaged type) leaves the units unset, not the log unread
                super().set_unit_ids(unit_ids, unit_lookup)
            except (IndexError, KeyError, TypeError, ValueError):
                self.instance_field = None

        def set_mult_ids(self, mult_ids: str, mult_lookup: object) -> None:
            try:
                super().set_mult_ids(mult_ids, mult_lookup)
            except (IndexError, KeyError, TypeError, ValueError):
                pass

    return TolerantFormat


@functools.cache
def _reader_class() -> Any:
    """pymavlink's binary DataFlash reader, made tolerant and quiet by a subclass: pymavlink itself is left as it is.

    DFReader_binary builds each format with the module's ``DFFormat`` and reports what it skips
    with the builtin ``print``, both looked up among its module's globals. The subclass runs the
    same code of the three methods that do (``__init__``, the Python indexer ``init_arrays``,
    ``_parse_next``) over a private copy of those globals in which ``DFFormat`` is the tolerant
    subclass and ``print`` says nothing, so every other user of pymavlink in the process (a
    tlog read, a user's own DFReader) keeps pymavlink's own behaviour.
    """
    from pymavlink import DFReader as module

    namespace = {**vars(module), "DFFormat": _tolerant_format(module.DFFormat), "print": _quiet}
    base = module.DFReader_binary

    def own(f: Any) -> Any:
        """``f``'s code with ``namespace`` as its globals."""
        g = types.FunctionType(f.__code__, namespace, f.__name__, f.__defaults__, f.__closure__)
        g.__kwdefaults__ = f.__kwdefaults__
        return g

    class QuietTolerantReader(base):  # type: ignore[misc, valid-type]  # pymavlink is untyped
        __init__ = own(base.__init__)
        init_arrays = own(base.init_arrays)
        _parse_next = own(base._parse_next)

        def init_arrays_fast(self, progress_callback: object = None) -> None:
            """The Python indexer: the C one writes its findings to file descriptor 2 (no faster on small.BIN)."""
            self.init_arrays(progress_callback)

    return QuietTolerantReader


def _reader(path: Path) -> Any:
    """pymavlink's DataFlash reader of ``path`` (it indexes the whole file when opened)."""
    reader = _reader_class()
    try:
        return reader(str(path), zero_time_base=False)
    except OSError as err:
        raise LogFormatError(path, f"cannot be read: {err.strerror or err}") from err
    except Exception as err:  # pymavlink raises anything on damaged bytes
        raise LogCorruptError(path, f"damaged DataFlash log ({type(err).__name__}: {err})") from err


def _schema(fmt: Any) -> Schema:
    cols = list(fmt.columns)
    numbers = tuple(c for c, ch in zip(cols, fmt.format) if ch not in _TEXT_CHARS and ch != "a")
    texts = tuple(c for c, ch in zip(cols, fmt.format) if ch in _TEXT_CHARS)
    return Schema(fmt.name, numbers, texts)


def open_dataflash(path: Path) -> RawLog:
    """A DataFlash log as a RawLog: a connection per message type its index lists."""
    r = _reader(path)
    schemas: dict[str, Schema] = {}
    damaged: list[str] = []
    for mtype, fmt in r.formats.items():
        if fmt.name.startswith(DAMAGED) and r.counts[mtype] > 0:
            damaged.append(f"type {mtype} ({r.counts[mtype]} records)")
        elif fmt.name not in _SCHEMA_TYPES and r.counts[mtype] > 0:
            schemas[fmt.name] = _schema(fmt)
    if not schemas:
        r.close()
        raise LogCorruptError(path, "DataFlash log without any message after its format records")
    offset_ns = _wall_offset_ns(r)
    r.rewind()
    instances = {d.source: _instances(r, d.source, d.instance) for d in DERIVED["dataflash"] if d.instance}
    r.rewind()
    found = [LogIssue("bad-data", f"damaged format record(s), their records skipped: {', '.join(damaged)}")]

    def records(issues: list[LogIssue]) -> Iterator[Record]:
        issues.extend(found if damaged else ())
        return _records(r, schemas, offset_ns, issues)

    return as_rawlog(Source(path, "dataflash", schemas, records, r.close, instances))


#: records of a multi-sensor type looked at to find its instances (they interleave)
_INSTANCE_SCAN = 200


def _instances(r: Any, name: str, field: str) -> tuple[int, ...]:
    """The instances of message type ``name`` (its ``field`` values) among its first records."""
    if name not in r.name_to_id or not r.counts[r.name_to_id[name]]:
        return ()
    seen: set[int] = set()
    for _ in range(_INSTANCE_SCAN):
        m = r.recv_match(type=name)
        if m is None:
            break
        try:
            seen.add(int(getattr(m, field)))
        except (AttributeError, TypeError, ValueError, OverflowError):  # NaN / inf: damage, one sensor assumed
            seen.add(0)  # an older format without the field: one sensor
    return tuple(sorted(seen))


def _wall_offset_ns(r: Any) -> int:
    """UNIX time minus boot time from the first GPS record with a 3D fix; 0 when the log has none."""
    if "GPS" not in r.name_to_id or not r.counts[r.name_to_id["GPS"]]:
        return 0
    for _ in range(1000):
        m = r.recv_match(type="GPS")
        if m is None:
            break
        try:
            if int(m.Status) >= 3 and int(m.GWk) > 0:
                unix_ms = (_GPS_EPOCH_S - _GPS_LEAP_S) * 1000 + int(m.GWk) * 604_800_000 + int(m.GMS)
                if unix_ms < _WALL_MAX_MS:  # week 65535 is legal, but 1,256 years on: no clock to shift onto
                    return unix_ms * 1_000_000 - int(m.TimeUS) * 1000
        except (AttributeError, TypeError, ValueError, OverflowError):
            continue
    return 0


def _records(r: Any, schemas: dict[str, Schema], offset_ns: int, issues: list[LogIssue]) -> Iterator[Record]:
    """The log's records in file order, with the bytes pymavlink skipped and the damaged times counted."""
    skipped = jumps = 0
    last = base_us = -1
    pending: list[tuple[str, tuple[float, ...], tuple[str, ...]]] = []
    convs: dict[str, tuple[Any, _Convert, int]] = {}
    while True:
        before = r.offset
        m = r.recv_msg()
        if m is None:
            break
        skipped += r.offset - before - m.fmt.len
        name = m.fmt.name
        s = schemas.get(name)
        if s is None:
            if name not in _SCHEMA_TYPES and not name.startswith(DAMAGED):
                yield name, max(last, 0), max(last, 0), (), (), 0  # the RawLog side drops and counts it
            continue
        conv = convs.get(name)
        if conv is None or conv[0] is not m.fmt:
            conv = convs[name] = (
                m.fmt,
                _converter(m.fmt, s),
                s.numbers.index("TimeUS") if "TimeUS" in s.numbers else -1,
            )
        nums, texts = conv[1](m._elements)
        if conv[2] >= 0:
            if base_us < 0 and math.isfinite(nums[conv[2]]):
                base_us = _base_us(int(nums[conv[2]]), offset_ns, issues)
            t = _time_ns(nums[conv[2]], base_us, offset_ns)
            if t < 0 and last < 0:  # a damaged first time: the record waits for the first good one
                jumps += 1
                pending.append((name, nums, texts))
                continue
            if t < 0 or (last >= 0 and abs(t - last) > MAX_JUMP_NS):
                jumps, t = jumps + 1, last
            if last < 0:
                yield from ((n, t, t, a, b, 0) for n, a, b in pending)
                pending = []
            last = t
        elif last < 0:
            pending.append((name, nums, texts))  # before the first time: given it once known
            continue
        else:
            t = last
        yield name, t, t, nums, texts, 0
    _finish(r, skipped, jumps, issues)


_Convert = Callable[[list[Any]], tuple[tuple[float, ...], tuple[str, ...]]]


def _base_us(first_us: int, offset_ns: int, issues: list[LogIssue]) -> int:
    """The TimeUS counted as 0: none (0), unless the first time in ns would not fit an int64.

    TimeUS is a uint64 and any value is legal; the time columns are int64 ns, so a log whose
    clock starts past 2^63 ns is counted from its first record instead (and said so).
    """
    if first_us * 1000 + offset_ns < MAX_TIME_NS:
        return 0
    issues.append(LogIssue("bad-data", f"TimeUS starts at {first_us} us (past int64 ns): times counted from there"))
    return first_us


def _time_ns(time_us: float, base_us: int, offset_ns: int) -> int:
    """A record's time in ns from its TimeUS; -1 when it is no time (NaN, before the base, past int64)."""
    if not math.isfinite(time_us):
        return -1
    t = (int(time_us) - max(base_us, 0)) * 1000 + offset_ns
    return t if 0 <= t < MAX_TIME_NS else -1


def _converter(fmt: Any, s: Schema) -> _Convert:
    """A record's raw elements -> (numbers, texts) of ``s``, as pymavlink's ``DFMessage`` attributes give them.

    Done once per format instead of per field and message through
    ``DFMessage.__getattr__`` (half of the reading time): the same scaling
    (a multiplier below 1 applied as a division by its inverse, as pymavlink
    does for accuracy), texts cut at their first NUL; a column the format
    lacks is NaN / "".
    """
    nums: list[tuple[int, float, float]] = []  # (index, divisor, factor): one of them 1.0
    for c in s.numbers:
        i = fmt.colhash.get(c, -1)
        mult = fmt.msg_mults[i] if i >= 0 else None
        if mult is None:
            nums.append((i, 1.0, 1.0))
        elif 0.0 < mult < 1.0:
            nums.append((i, 1.0 / mult, 1.0))
        else:
            nums.append((i, 1.0, float(mult)))
    texts = [fmt.colhash.get(c, -1) for c in s.texts]
    plain = [i for i, d, f in nums] if all(i >= 0 and d == f == 1.0 for i, d, f in nums) else None

    def convert(el: list[Any]) -> tuple[tuple[float, ...], tuple[str, ...]]:
        if plain is not None:
            values = tuple(float(el[i]) for i in plain)
        else:
            values = tuple(float(el[i]) / d * f if i >= 0 else math.nan for i, d, f in nums)
        return values, tuple(_text(el[i]) if i >= 0 else "" for i in texts)

    return convert


def _text(v: object) -> str:
    if isinstance(v, bytes):
        try:
            text = v.decode("utf-8")
        except UnicodeDecodeError:
            text = v.decode("ISO-8859-1")
    else:
        text = str(v)
    return text.split("\0", 1)[0]


def _finish(r: Any, skipped: int, jumps: int, issues: list[LogIssue]) -> None:
    """Issues for what the pass did not read: skipped bytes, damaged times, a cut-off tail."""
    if skipped > 0:
        issues.append(LogIssue("bad-data", f"{skipped} damaged bytes between records were skipped"))
    if jumps:
        issues.append(LogIssue("bad-data", f"{jumps} records with a damaged TimeUS took the previous record's time"))
    rest = bytes(r.data_map[r.offset : r.data_len])
    if rest.strip(b"\x00\xff"):
        issues.append(
            LogIssue(
                "salvaged",
                f"file damaged or cut off at byte {r.offset} of {r.data_len}: "
                f"kept the records before it ({len(rest)} bytes not a whole record)",
            )
        )
