"""ArduPilot DataFlash logs (``.BIN``): pymavlink's DFReader, records on ``TimeUS``.

DataFlash has no checksums: a damaged record header is found (pymavlink skips
to the next ``0xA3 0x95``, counted here as ``bad-data``), a damaged value is
not. Times: ``TimeUS`` (microseconds since boot) as both stamp and log time,
shifted onto the wall clock when the log has a GPS fix (``GPS.GWk``/``GMS``);
records without ``TimeUS`` take the previous record's time.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..errors import LogCorruptError, LogFormatError
from ..issues import LogIssue
from .ardupilot import MAX_JUMP_NS, Record, Schema, Source, as_rawlog
from .base import RawLog

#: the records that define the others; not messages of their own
_SCHEMA_TYPES = frozenset({"FMT", "FMTU", "UNIT", "MULT"})
_TEXT_CHARS = frozenset("nNZ")
#: GPS week 0 began 1980-01-06 (UNIX 315964800 s); GPS time runs 18 s ahead of UTC (since 2017)
_GPS_EPOCH_S = 315_964_800
_GPS_LEAP_S = 18


def _quiet(*args: object, **kwargs: object) -> None:
    """pymavlink's DFReader prints its findings; here they become issues instead."""


#: the name given to a message type whose FMT record is damaged (its records are skipped)
DAMAGED = "DAMAGED_FMT_"


def _tolerant_formats(DFReader: Any) -> None:
    """Make pymavlink's DFFormat accept a damaged FMT record instead of failing the whole log.

    Both of pymavlink's indexers raise on a format character they do not know
    (one flipped byte in one of ~150 FMT records); the type is named
    ``DAMAGED_FMT_<id>`` instead, with no fields, so its records are skipped.
    """
    base = DFReader.DFFormat
    if getattr(base, "uuvlab_tolerant", False):
        return

    class TolerantFormat(base):  # type: ignore[misc, valid-type]  # pymavlink is untyped
        uuvlab_tolerant = True

        def __init__(self, ftype: int, name: str, flen: int, fmt: str, columns: str, oldfmt: object = None) -> None:
            try:
                super().__init__(ftype, name, flen, fmt, columns, oldfmt)
            except Exception:  # noqa: BLE001 - pymavlink raises a bare Exception for an unknown format character
                super().__init__(ftype, f"{DAMAGED}{ftype}", flen, "B" * max(int(flen) - 3, 0), "", oldfmt)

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

    DFReader.DFFormat = TolerantFormat


def _reader(path: Path) -> Any:
    """pymavlink's DataFlash reader of ``path`` (it indexes the whole file when opened)."""
    from pymavlink import DFReader

    # DFReader prints through the builtin; a module global shadows it for that module only.
    DFReader.print = _quiet
    _tolerant_formats(DFReader)

    class PythonIndexed(DFReader.DFReader_binary):  # type: ignore[misc]  # pymavlink is untyped
        """The Python indexer: the C one writes its findings to file descriptor 2 (no faster on small.BIN)."""

        def init_arrays_fast(self, progress_callback: object = None) -> None:
            self.init_arrays(progress_callback)

    try:
        return PythonIndexed(str(path), zero_time_base=False)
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
    found = [LogIssue("bad-data", f"damaged format record(s), their records skipped: {', '.join(damaged)}")]

    def records(issues: list[LogIssue]) -> Iterator[Record]:
        issues.extend(found if damaged else ())
        return _records(r, schemas, offset_ns, issues)

    return as_rawlog(Source(path, "dataflash", schemas, records, r.close))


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
                return unix_ms * 1_000_000 - int(m.TimeUS) * 1000
        except (AttributeError, TypeError, ValueError):
            continue
    return 0


def _records(r: Any, schemas: dict[str, Schema], offset_ns: int, issues: list[LogIssue]) -> Iterator[Record]:
    """The log's records in file order, with the bytes pymavlink skipped and the damaged times counted."""
    skipped = jumps = 0
    last = -1
    pending: list[tuple[str, tuple[float, ...], tuple[str, ...]]] = []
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
        nums = tuple(_number(getattr(m, c)) for c in s.numbers)
        texts = tuple(str(getattr(m, c)) for c in s.texts)
        if "TimeUS" in s.numbers:
            t = int(nums[0] if s.numbers[0] == "TimeUS" else nums[s.numbers.index("TimeUS")]) * 1000 + offset_ns
            if last >= 0 and abs(t - last) > MAX_JUMP_NS:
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


def _number(v: object) -> float:
    try:
        return float(v)  # type: ignore[arg-type]  # arg-type: pymavlink's values are ints, floats or bools
    except (TypeError, ValueError):
        return float("nan")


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
