"""Run as a script: start writing a log, flush part of it, say so, then wait to be killed.

``python killed_writer.py FORMAT PATH [close]``: FORMAT is ros1, mcap or ros2-sqlite3;
with ``close`` the writer finishes the file properly instead (index, summary).
The writers are rosbags' and mcap's own (not uuvlab's, which stage their
output), so what a SIGKILL leaves is what a crashed recorder leaves.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from uuvlab.logs.types import typestore

TOPIC = "/compass/heading"
N = 400


def _heading(store, i):
    Heading = store.types["uuv_msgs/msg/Heading"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    kw = dict(stamp=Time(sec=100 + i // 10, nanosec=(i % 10) * 100_000_000), frame_id="compass")
    if "seq" in store.fielddefs["std_msgs/msg/Header"][1][0]:
        kw["seq"] = i
    try:
        header = Header(**kw)
    except TypeError:
        header = Header(seq=i, **kw)
    return Heading(header=header, heading_deg=float(i % 360))


def main(fmt: str, path: Path, close: bool = False) -> None:
    if fmt == "ros1":
        from rosbags.rosbag1 import Writer

        store = typestore("ros1")
        w = Writer(path)
        w.chunk_threshold = 2048  # many small chunks: a kill leaves whole chunks behind
        w.open()
        conn = w.add_connection(TOPIC, "uuv_msgs/msg/Heading", typestore=store)
        for i in range(N):
            w.write(
                conn,
                100_000_000_000 + i * 100_000_000,
                store.serialize_ros1(_heading(store, i), "uuv_msgs/msg/Heading"),
            )
        w.bio.flush()
        if close:
            w.close()
            return
    elif fmt == "mcap":
        from mcap.writer import Writer

        from uuvlab.logs.types import uuv_msg_texts

        store = typestore("ros2")
        f = path.open("wb")
        w = Writer(f, chunk_size=2048)
        w.start(profile="ros2", library="killed")
        text = (
            uuv_msg_texts()["uuv_msgs/msg/Heading"]
            + "\n"
            + "=" * 80
            + "\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
            + "=" * 80
            + "\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
        )
        sid = w.register_schema("uuv_msgs/msg/Heading", "ros2msg", text.encode())
        cid = w.register_channel(TOPIC, "cdr", sid)
        for i in range(N):
            t = 100_000_000_000 + i * 100_000_000
            w.add_message(cid, t, bytes(store.serialize_cdr(_heading(store, i), "uuv_msgs/msg/Heading")), t)
        f.flush()
        if close:
            w.finish()
            f.close()
            return
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer

        store = typestore("ros2")
        w = Writer(path, version=8, storage_plugin=StoragePlugin.SQLITE3)
        w.open()
        conn = w.add_connection(TOPIC, "uuv_msgs/msg/Heading", typestore=store)
        for i in range(N):
            w.write(
                conn,
                100_000_000_000 + i * 100_000_000,
                bytes(store.serialize_cdr(_heading(store, i), "uuv_msgs/msg/Heading")),
            )
    print("ready", flush=True)
    time.sleep(60)


if __name__ == "__main__":
    main(sys.argv[1], Path(sys.argv[2]), close=sys.argv[3:] == ["close"])
