"""MAVLink telemetry logs (``.tlog``, as QGroundControl and MAVProxy write them), through pymavlink.

Each record is an 8-byte big-endian UNIX time in microseconds (when the
ground station received the packet) and one MAVLink packet. That receive
time is every message's log time. The stamp is the vehicle's own clock where
the message has one (``time_boot_ms``, or ``time_usec`` since boot) moved onto
the receive clock by the smallest receive delay seen (per boot: the boot clock
restarts), else the receive time: radio links deliver packets in bunches, the
vehicle stamps them at their true rate. MAVLink packets carry a CRC: packets that
fail it are pymavlink's ``BAD_DATA``, counted as a ``bad-data`` issue. A
tlog has no index, so the file is read once when opened (the message types
must be known before the messages: ``RawLog``); tlogs are telemetry-rate and
small next to DataFlash logs.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..ardusub import DERIVED
from ..errors import LogCorruptError, LogFormatError
from ..issues import LogIssue
from .ardupilot import MAX_JUMP_NS, MAX_TIME_NS, Record, Schema, Source, as_rawlog, finite_ints
from .base import RawLog, salvage


def _schema(msg: Any) -> Schema:
    """Numbers (scalars) then texts (char arrays) of a MAVLink message type; other arrays are left out."""
    numbers: list[str] = []
    texts: list[str] = []
    for name in msg.get_fieldnames():
        i = msg.ordered_fieldnames.index(name) if name in msg.ordered_fieldnames else -1
        length = msg.array_lengths[i] if i >= 0 else 0
        kind = msg.fieldtypes[msg.fieldnames.index(name)]
        if kind == "char":
            texts.append(name)
        elif length == 0:
            numbers.append(name)
    return Schema(msg.get_type(), tuple(numbers), tuple(texts))


def _number(v: object) -> float:
    try:
        return float(v)  # type: ignore[arg-type]  # arg-type: MAVLink scalars are ints or floats
    except (TypeError, ValueError):
        return float("nan")


def _read_all(path: Path) -> tuple[dict[str, Schema], list[Record], list[LogIssue]]:
    """Every packet of the tlog, with the issues of reading it (bad packets, damaged times, a cut tail)."""
    from pymavlink import mavutil

    try:
        f = mavutil.mavlogfile(str(path), notimestamps=False)
    except OSError as err:
        raise LogFormatError(path, f"cannot be read: {err.strerror or err}") from err
    issues: list[LogIssue] = []
    schemas: dict[str, Schema] = {}
    records: list[Record] = []
    bad = unknown = jumps = 0
    last = end = -1
    try:
        while True:
            m = f.recv_msg()
            if m is None:
                break
            end = f.f.tell()  # pymavlink reads a record's bytes exactly: here the packet ends
            name = m.get_type()
            if name == "BAD_DATA" or name.startswith("UNKNOWN_"):
                # UNKNOWN_<id>: an id the dialect lacks, so no CRC could be checked (often damage)
                bad, unknown = bad + (name == "BAD_DATA"), unknown + (name != "BAD_DATA")
                continue
            t = round(float(m._timestamp) * 1e6) * 1000
            if not 0 <= t < MAX_TIME_NS or (last >= 0 and abs(t - last) > MAX_JUMP_NS):
                jumps, t = jumps + 1, max(last, 0)
            last = t
            rec = _record(schemas, m, name, t)
            if rec is None:
                bad += 1
            else:
                records.append(rec)
    except Exception as err:  # noqa: BLE001 - pymavlink raises anything on damaged bytes
        salvage(path, issues, len(records), err, f"at byte {f.f.tell()}")
    finally:
        leftover = f.mav.buf_len() if hasattr(f.mav, "buf_len") else 0
        # a cut inside a record's 8-byte time: pymavlink reads the stub and stops without a word
        leftover = leftover or max(f.f.seek(0, 2) - max(end, 0), 0)
        f.close()
    if unknown:
        issues.append(
            LogIssue("bad-data", f"{unknown} packets of message ids the ardupilotmega dialect lacks, skipped")
        )
    _issues(path, records, bad, jumps, leftover, issues)
    return schemas, _on_receive_clock(records), issues


def _record(schemas: dict[str, Schema], m: Any, name: str, t: int) -> Record | None:
    """One packet as a record (its type's schema made on first sight); None when its fields are unusable."""
    try:
        s = schemas.get(name)
        if s is None:
            s = schemas[name] = _schema(m)
        nums = tuple(_number(getattr(m, c)) for c in s.numbers)
        texts = tuple(str(getattr(m, c)) for c in s.texts)
        return name, _boot_ns(s, nums), t, nums, texts, int(m.get_srcComponent())
    except (AttributeError, ValueError, TypeError, IndexError):
        return None


#: a time_usec below this (11.6 days) counts from boot; above, it is a UNIX time
_BOOT_US_MAX = 1_000_000_000_000
#: the boot clock going back by more than this is a reboot
_REBOOT_NS = 1_000_000_000


def _boot_ns(s: Schema, nums: tuple[float, ...]) -> int:
    """The vehicle's time since boot of a message (ns), or -1 when it carries none."""
    for name, scale in (("time_boot_ms", 1_000_000), ("time_usec", 1000)):
        if name in s.numbers:
            v = nums[s.numbers.index(name)]
            if 0 < v < _BOOT_US_MAX and (scale == 1_000_000 or v < _BOOT_US_MAX):
                return int(v) * scale
    return -1


def _on_receive_clock(records: list[Record]) -> list[Record]:
    """The records with their boot-clock stamps (-1: none) replaced by stamps on the receive clock."""
    segment = [0] * len(records)
    offsets: dict[int, int] = {}
    seg, prev = 0, -1
    for k, (_, boot, t, _, _, _) in enumerate(records):
        if boot < 0:
            continue
        if prev >= 0 and boot < prev - _REBOOT_NS:
            seg += 1
        prev = boot
        segment[k] = seg
        offsets[seg] = min(offsets.get(seg, t - boot), t - boot)
    return [
        (n, boot + offsets[segment[k]] if boot >= 0 else t, t, a, b, c)
        for k, (n, boot, t, a, b, c) in enumerate(records)
    ]


def _issues(path: Path, records: list[Record], bad: int, jumps: int, leftover: int, issues: list[LogIssue]) -> None:
    if not records:
        raise LogCorruptError(path, f"no MAVLink packet could be read ({bad} damaged)")
    if bad:
        issues.append(LogIssue("bad-data", f"{bad} MAVLink packets failed their CRC or framing (BAD_DATA), skipped"))
    if jumps:
        issues.append(LogIssue("bad-data", f"{jumps} records with a damaged timestamp took the previous record's time"))
    if leftover:
        issues.append(
            LogIssue("salvaged", f"file cut off: kept the {len(records)} packets before the last {leftover} bytes")
        )


def open_tlog(path: Path) -> RawLog:
    """A tlog as a RawLog: a connection per MAVLink message type it holds."""
    schemas, records, found = _read_all(path)

    def replay(issues: list[LogIssue]) -> Iterator[Record]:
        issues.extend(found)
        yield from records

    instances: dict[str, tuple[int, ...]] = {}
    for d in DERIVED["tlog"]:
        s = schemas.get(d.source)
        if d.instance and s is not None and d.instance in s.numbers:
            k = s.numbers.index(d.instance)
            instances[d.source] = finite_ints(r[3][k] for r in records if r[0] == d.source)
    return as_rawlog(Source(path, "tlog", schemas, replay, instances=instances))
