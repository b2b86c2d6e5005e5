"""ArduPilot DataFlash and tlog logs read into MissionLog tables (issue 14).

Expectations come from the hand-made files' own numbers (tests/logs/test_ardupilot_files.py
packs them byte by byte) and, for the two real ArduSub logs, from pymavlink read directly.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from pymavlink import DFReader, mavutil

from uuvlab.logs import open_log
from uuvlab.logs.ardulog import flight_events
from uuvlab.logs.ardusub import mode_name, pwm_to_command
from uuvlab.logs.detect import DATAFLASH, TLOG, detect
from uuvlab.logs.topicmap import parse_map

from .paths import DATA
from .test_ardupilot_files import T0_US, heading_hold_bin, heading_hold_tlog

BIN = DATA / "ardusub" / "small.BIN"
TLOG_FILE = DATA / "ardusub" / "small.tlog"


def test_detected_by_content_not_suffix(tmp_path: Path) -> None:
    for src, kind in ((BIN, DATAFLASH), (TLOG_FILE, TLOG)):
        renamed = tmp_path / f"{kind}.dat"
        shutil.copyfile(src, renamed)
        assert detect(src) == kind and detect(renamed) == kind
    assert detect(heading_hold_bin(tmp_path / "x.log")) == DATAFLASH
    assert detect(heading_hold_tlog(tmp_path / "y.log")) == TLOG


def test_pwm_normalisation() -> None:
    assert [pwm_to_command(p) for p in (1100, 1300, 1500, 1700, 1900, 2000)] == [-1.0, -0.5, 0.0, 0.5, 1.0, 1.0]
    assert math.isnan(pwm_to_command(0)) and mode_name(19) == "MANUAL" and mode_name(99) == "MODE_99"


def test_handmade_dataflash_tables(tmp_path: Path) -> None:
    log = open_log(heading_hold_bin(tmp_path / "hold.BIN", n=200), cache=False)
    assert log.meta.format == "dataflash"
    h, tg, th = log.heading, log.target, log.thrusters
    assert len(h) == len(tg) == len(th) == 200
    # TimeUS is the stamp: 5 s + k * 0.1 s since boot; t_s from the first record (the PARM at 4.999 s)
    assert h.stamp_ns.iloc[0] == 5_000_000_000 and h.stamp_ns.iloc[1] == 5_100_000_000
    assert h.t_s.iloc[0] == pytest.approx(0.001) and h.t_s.iloc[-1] == pytest.approx(0.001 + 19.9)
    # Yaw 359 +- 1 crosses north: 0.0 and 358.0 degrees, compass [0, 360)
    assert list(h.heading_deg.iloc[:4]) == [0.0, 358.0, 0.0, 358.0]
    assert set(tg.heading_deg) == {359.0}
    # RCOU 1500, 1900, 1100, 1700 us -> 0, 1, -1, 0.5; at an end stop: saturated
    row = th.iloc[0]
    assert (row.t1_n, row.t2_n, row.t3_n, row.t4_n, bool(row.saturated)) == (0.0, 1.0, -1.0, 0.5, True)
    topics = {t.name: t.count for t in log.meta.topics}
    assert topics["/ATT"] == 200 and topics["/RCOU"] == 200 and topics["/PARM"] == 2 and topics["/MODE"] == 1
    assert not [i for i in log.issues if i.code in ("salvaged", "bad-data")]


def test_handmade_tlog_tables_on_the_vehicle_clock(tmp_path: Path) -> None:
    log = open_log(heading_hold_tlog(tmp_path / "hold.tlog", n=100), cache=False)
    assert log.meta.format == "tlog"
    h, tg, th = log.heading, log.target, log.thrusters
    assert len(h) == len(tg) == len(th) == 100
    # yaw -pi/2 +- 0.01 rad (NED) -> 270 -+ 0.573 deg; nav_bearing -90 -> 270
    assert h.heading_deg.iloc[0] == pytest.approx(270.0 + math.degrees(0.01))
    assert h.heading_deg.iloc[1] == pytest.approx(270.0 - math.degrees(0.01))
    assert set(tg.heading_deg) == {270.0}
    # packets arrive in pairs 0.2 s apart; the stamps follow time_boot_ms: every 0.1 s
    assert np.allclose(np.diff(h.stamp_ns.to_numpy()), 100_000_000)
    assert h.log_time_ns.iloc[0] == (T0_US + 1_000_500) * 1000
    row = th.iloc[0]
    assert (row.t1_n, row.t2_n, row.t3_n, row.t4_n) == (0.0, 1.0, -1.0, -0.5)


def test_real_dataflash_matches_pymavlink() -> None:
    log = open_log(BIN, cache=False)
    r = DFReader.DFReader_binary(str(BIN))
    att = []
    while (m := r.recv_match(type="ATT")) is not None:
        att.append((m.TimeUS * 1000, m.Yaw % 360.0, m.DesYaw % 360.0))
    want = np.asarray(att)
    assert len(log.heading) == len(log.target) == len(want) == 237
    assert np.array_equal(log.heading.stamp_ns.to_numpy(), want[:, 0].astype(np.int64))
    assert np.allclose(log.heading.heading_deg.to_numpy(), want[:, 1])
    assert np.allclose(log.target.heading_deg.to_numpy(), want[:, 2])
    assert len(log.thrusters) == 237 and log.thrusters.t1_n.between(-1, 1).all()
    assert log.meta.duration_s == pytest.approx(135.6, abs=0.1)


def test_real_tlog_matches_pymavlink() -> None:
    log = open_log(TLOG_FILE, cache=False)
    f = mavutil.mavlogfile(str(TLOG_FILE))
    yaws, bad = [], 0
    while (m := f.recv_msg()) is not None:
        if m.get_type() == "ATTITUDE":
            yaws.append(math.degrees(m.yaw) % 360.0)
        bad += m.get_type() == "BAD_DATA"
    assert len(log.heading) == len(yaws) == 5245
    assert np.allclose(log.heading.heading_deg.to_numpy(), yaws)
    assert len(log.target) == 528 and len(log.thrusters) == 528
    assert bad == 4 and any(i.code == "bad-data" and "4 MAVLink packets" in i.message for i in log.issues)


def test_topic_map_names_dataflash_fields(tmp_path: Path) -> None:
    """``topic = "/ATT"``, ``field = "DesYaw"``: a map reads the raw message types like ROS topics."""
    tm = parse_map('[heading]\ntopic = "/ATT"\nfield = "DesYaw"\n\n[target]\ntopic = "/ATT"\nfield = "Yaw"\n')
    log = open_log(heading_hold_bin(tmp_path / "hold.BIN", n=20), tm, cache=False)
    assert set(log.heading.heading_deg) == {359.0} and list(log.target.heading_deg.iloc[:2]) == [0.0, 358.0]
    assert log.heading.stamp_ns.iloc[0] == 5_000_000_000


def test_flight_events_table(tmp_path: Path) -> None:
    made = flight_events(heading_hold_bin(tmp_path / "hold.BIN", n=5))
    assert list(made.kind) == ["mode"] and made.text.iloc[0] == "ALT_HOLD (reason 1)" and made.code.iloc[0] == 2.0
    tl = flight_events(heading_hold_tlog(tmp_path / "hold.tlog", n=5))
    assert [(k, c, t) for k, c, t in zip(tl.kind, tl.code, tl.text)] == [("mode", 2.0, "ALT_HOLD")]
    real = flight_events(BIN)
    log = open_log(BIN, cache=False)
    first_mode = real[real.kind == "mode"].iloc[0]
    assert first_mode.text == "MANUAL (reason 1)" and first_mode.stamp_ns == 265_653_262_000
    assert ("event", 11.0, "DISARMED") in set(zip(real.kind, real.code, real.text))
    on_log_axis = flight_events(BIN, start_ns=log.meta.start_ns)
    assert on_log_axis.t_s.iloc[0] == pytest.approx((265_653_186_000 - log.meta.start_ns) / 1e9)
    assert flight_events(TLOG_FILE).query("kind == 'arm'").text.tolist() == ["armed", "disarmed"]


def test_missionlog_modes_on_the_log_axis(tmp_path: Path) -> None:
    log = open_log(heading_hold_bin(tmp_path / "hold.BIN", n=5), cache=False)
    # MODE at 4.9995 s since boot, the log starting with the PARM at 4.999 s
    assert list(log.modes["mode"]) == ["ALT_HOLD"] and log.modes.t_s.iloc[0] == pytest.approx(0.0005)
    assert open_log(DATA / "public" / "test.bag", cache=False).modes.empty
    real = open_log(TLOG_FILE)  # through the cache: the modes are read from the file, not stored
    assert list(real.modes["mode"]) == ["MANUAL"] and 0 < real.modes.t_s.iloc[0] < real.meta.duration_s


def test_every_dataflash_field_equals_pymavlinks_attribute() -> None:
    """The raw topics carry each record's fields as pymavlink's DFMessage attributes give them."""
    from uuvlab.logs import open_raw
    from uuvlab.logs.ingest.decode import Decoders

    r = DFReader.DFReader_binary(str(BIN))
    want = []
    while (m := r.recv_msg()) is not None:
        if m.fmt.name not in ("FMT", "FMTU", "UNIT", "MULT"):
            want.append(m)
    decoders = Decoders()
    got = []
    with open_raw(BIN) as raw:
        des = {cid: decoders.make(c)[0] for cid, c in raw.connections.items() if c.msgtype.startswith("ardupilot/")}
        got = [(raw.connections[cid].topic, des[cid](data)) for cid, _, data in raw.iterate() if cid in des]
    assert len(got) == len(want) == 7158
    for (topic, msg), m in zip(got, want):
        assert topic == "/" + m.fmt.name
        for col, ch in zip(m.fmt.columns, m.fmt.format):
            if ch == "a":
                continue
            v = getattr(m, col)
            assert getattr(msg, col) == (v if isinstance(v, str) else float(v)), (topic, col)


def test_dataflash_on_the_wall_clock_when_gps_has_a_fix(tmp_path: Path) -> None:
    """GPS week 2280, 100 000 ms into it, at TimeUS 6 s: the log's times move onto UNIX time (GPS - UTC = 18 s)."""
    from .test_ardupilot_files import att, dataflash_bytes, record

    recs = [record("GPS", 5_500_000, 1, 99_500, 2280), record("GPS", 6_000_000, 3, 100_000, 2280)]
    recs += [att(5_000_000 + k * 100_000, 10.0, 10.0) for k in range(20)]
    p = tmp_path / "gps.BIN"
    p.write_bytes(dataflash_bytes(recs))
    log = open_log(p, cache=False)
    unix_at_6s_ns = (315_964_800 + 2280 * 604_800 + 100 - 18) * 1_000_000_000
    assert log.heading.stamp_ns.iloc[0] == unix_at_6s_ns - 1_000_000_000  # ATT at TimeUS 5 s
    assert log.meta.start_ns == unix_at_6s_ns - 1_000_000_000
    assert log.heading.t_s.iloc[0] == 0.0 and log.meta.duration_s == pytest.approx(1.9)


RANGE_MAP = """
[[ranges]]
topic = "/rangefinder/0"
probe = "bow_right"
field = "range"
min_field = "min_range"
max_field = "max_range"

[[ranges]]
topic = "/rangefinder/1"
probe = "stern_right"
field = "range"
min_field = "min_range"
max_field = "max_range"
"""


def test_rangefinders_one_topic_per_instance_mapped_to_probes(tmp_path: Path) -> None:
    from pymavlink.dialects.v20 import ardupilotmega as mavlink2

    from .test_ardupilot_files import dataflash_bytes, record, tlog_bytes

    # DataFlash: two sensors interleaved, Dist in centimetres on file (format C), 1.50 m and 2.25 m
    recs = [
        r for k in range(10) for r in (record("RFND", 1000 + k, 0, 150, 1, 2), record("RFND", 1001 + k, 1, 225, 1, 2))
    ]
    p = tmp_path / "rf.BIN"
    p.write_bytes(dataflash_bytes(recs))
    log = open_log(p, parse_map(RANGE_MAP), cache=False)
    assert {t.name for t in log.meta.topics} >= {"/rangefinder/0", "/rangefinder/1", "/RFND"}
    got = log.ranges.groupby("probe")["range_m"].agg(["count", "min", "max"])
    assert got.loc["bow_right"].tolist() == [10, 1.5, 1.5] and got.loc["stern_right"].tolist() == [10, 2.25, 2.25]
    # tlog: DISTANCE_SENSOR in cm with its limits
    pk = [
        (T0_US + k * 100_000, mavlink2.MAVLink_distance_sensor_message(k * 100, 20, 5000, 180, 1, 0, 25, 0))
        for k in range(5)
    ]
    q = tmp_path / "rf.tlog"
    q.write_bytes(tlog_bytes(pk))
    r = open_log(q, parse_map(RANGE_MAP), cache=False).ranges  # /rangefinder/1 absent: listed as missing
    assert len(r) == 5 and set(r.probe) == {"bow_right"}
    # sensor_msgs/Range holds float32
    assert np.allclose(r.range_m, 1.8) and np.allclose(r.min_range_m, 0.2) and np.allclose(r.max_range_m, 50.0)
