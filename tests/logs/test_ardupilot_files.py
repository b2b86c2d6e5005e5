"""Small ArduPilot logs made here: DataFlash by hand from FMT records, tlogs with pymavlink's MAVLink encoder.

The DataFlash writer packs the bytes itself (record header 0xA3 0x95, type,
then the body as the FMT record's format string says), so what the reader
finds is checked against a file uuvlab's reader did not write. The tests here
check the writers against pymavlink's own reading.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Sequence
from pathlib import Path

from pymavlink import DFReader
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

HEAD = b"\xa3\x95"
#: DataFlash format characters -> struct codes (pymavlink DFReader.FORMAT_TO_STRUCT, the ones used here)
_STRUCT = {
    "Q": "Q",
    "c": "h",
    "C": "H",
    "H": "H",
    "B": "B",
    "M": "B",
    "n": "4s",
    "N": "16s",
    "Z": "64s",
    "f": "f",
    "I": "I",
}
#: name -> (type id, format, columns)
FORMATS: dict[str, tuple[int, str, str]] = {
    "ATT": (10, "QccccCCCCB", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw,ErrRP,ErrYaw,AEKF"),
    "RCOU": (11, "QHHHHHHHHHHHHHH", "TimeUS," + ",".join(f"C{k}" for k in range(1, 15))),
    "PARM": (12, "QNf", "TimeUS,Name,Value"),
    "MODE": (13, "QMBB", "TimeUS,Mode,ModeNum,Rsn"),
    # the GPS fields the wall clock comes from (ArduPilot's GPS record has more)
    "GPS": (14, "QBIH", "TimeUS,Status,GMS,GWk"),
    "RFND": (15, "QBCBB", "TimeUS,Instance,Dist,Stat,Orient"),
}


def _body(fmt: str, values: Sequence[object]) -> bytes:
    return struct.pack("<" + "".join(_STRUCT[c] for c in fmt), *values)


def fmt_record(type_id: int, name: str, fmt: str, columns: str) -> bytes:
    """A FMT record defining message type ``type_id`` (89 bytes, as ArduPilot writes it)."""
    length = 3 + struct.calcsize("<" + "".join(_STRUCT[c] for c in fmt))
    body = struct.pack("<BB4s16s64s", type_id, length, name.encode(), fmt.encode(), columns.encode())
    return HEAD + b"\x80" + body


def record(name: str, *values: object) -> bytes:
    """One data record of type ``name`` (FORMATS), values raw as stored (centidegrees for 'c'/'C')."""
    type_id, fmt, _ = FORMATS[name]
    return HEAD + bytes([type_id]) + _body(fmt, values)


def dataflash_bytes(records: Iterable[bytes], names: Iterable[str] = tuple(FORMATS)) -> bytes:
    """A DataFlash log: the FMT of FMT, the FMTs of ``names``, then ``records``."""
    head = fmt_record(0x80, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns")
    fmts = b"".join(fmt_record(FORMATS[n][0], n, FORMATS[n][1], FORMATS[n][2]) for n in names)
    return head + fmts + b"".join(records)


def att(t_us: int, des_yaw_deg: float, yaw_deg: float) -> bytes:
    """An ATT record (angles in degrees, stored in centidegrees)."""
    return record("ATT", t_us, 0, 0, 0, 0, round(des_yaw_deg * 100), round(yaw_deg * 100), 0, 0, 3)


def rcou(t_us: int, *pwm: int) -> bytes:
    """An RCOU record: C1.. as given, the rest 0 (output off)."""
    chans = list(pwm) + [0] * (14 - len(pwm))
    return record("RCOU", t_us, *chans)


def parm(t_us: int, name: str, value: float) -> bytes:
    """A PARM record."""
    return record("PARM", t_us, name.encode(), value)


def heading_hold_bin(path: Path, *, n: int = 200, t0_us: int = 5_000_000) -> Path:
    """A 20 s heading hold at 10 Hz: DesYaw 359.00, Yaw 359.00 + (+1, -1, +1, ...) (crossing north)."""
    recs = [parm(t0_us - 1000, "ATC_ANG_YAW_P", 4.5), parm(t0_us - 900, "PSC_POSZ_P", 1.0)]
    recs.append(record("MODE", t0_us - 500, 2, 2, 1))
    for k in range(n):
        t = t0_us + k * 100_000
        recs.append(att(t, 359.0, (359.0 + (1.0 if k % 2 == 0 else -1.0)) % 360.0))
        recs.append(rcou(t + 20, 1500, 1900, 1100, 1700, 1500, 1500))
    path.write_bytes(dataflash_bytes(recs))
    return path


def tlog_bytes(packets: Iterable[tuple[int, mavlink2.MAVLink_message]], *, sysid: int = 1, compid: int = 1) -> bytes:
    """A tlog: per packet the 8-byte big-endian UNIX microseconds, then the MAVLink v2 packet."""
    mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    out = b""
    for t_us, msg in packets:
        out += struct.pack(">Q", t_us) + msg.pack(mav)
    return out


T0_US = 1_700_000_000_000_000  # 2023-11-14


def heading_hold_tlog(path: Path, *, n: int = 100) -> Path:
    """10 s at 10 Hz: ATTITUDE yaw -pi/2 rad (270 deg) +- 0.01 rad, nav_bearing -90 (270 deg), servos.

    Packets arrive in pairs 0.2 s apart (a bunching link) while time_boot_ms runs at 100 ms.
    """
    import math

    pk: list[tuple[int, mavlink2.MAVLink_message]] = [
        (T0_US, mavlink2.MAVLink_heartbeat_message(12, 3, 81, 2, 4, 3)),
        (T0_US + 10, mavlink2.MAVLink_param_value_message(b"ATC_ANG_YAW_P", 6.0, 9, 2, 0)),
        (T0_US + 20, mavlink2.MAVLink_param_value_message(b"PILOT_SPEED", 0.5, 9, 2, 1)),
    ]
    for k in range(n):
        boot_ms = 10_000 + k * 100
        rx = T0_US + 1_000_000 + (k // 2) * 200_000 + 500  # received in pairs
        yaw = -math.pi / 2 + (0.01 if k % 2 == 0 else -0.01)
        pk.append((rx, mavlink2.MAVLink_attitude_message(boot_ms, 0.0, 0.0, yaw, 0.0, 0.0, 0.0)))
        pk.append((rx + 1, mavlink2.MAVLink_nav_controller_output_message(0.0, 0.0, -90, 0, 0, 0.0, 0.0, 0.0)))
        servos = [1500, 1900, 1100, 1300] + [1500] * 12
        pk.append((rx + 2, mavlink2.MAVLink_servo_output_raw_message(boot_ms * 1000, 0, *servos)))
    path.write_bytes(tlog_bytes(pk))
    return path


def test_handmade_dataflash_reads_in_pymavlink(tmp_path: Path) -> None:
    p = heading_hold_bin(tmp_path / "hold.BIN", n=10)
    r = DFReader.DFReader_binary(str(p))
    atts = []
    while (m := r.recv_match(type="ATT")) is not None:
        atts.append((m.TimeUS, m.DesYaw, m.Yaw))
    assert atts[0] == (5_000_000, 359.0, 0.0) and atts[1] == (5_100_000, 359.0, 358.0)
    assert len(atts) == 10


def test_handmade_tlog_reads_in_pymavlink(tmp_path: Path) -> None:
    from pymavlink import mavutil

    p = heading_hold_tlog(tmp_path / "hold.tlog", n=4)
    f = mavutil.mavlogfile(str(p))
    names = []
    while (m := f.recv_msg()) is not None:
        names.append(m.get_type())
    assert names.count("ATTITUDE") == 4 and "BAD_DATA" not in names
