"""Ingestion throughput of ``open_log`` on a one-hour mission log, per format.

The log: the simulator's ``pool-compass-10hz`` scenario for an hour (10 Hz
sonar per probe and compass, plus plan, control, thrusters and ground truth:
~360k messages), written by ``uuvlab.logs.writers`` in every format.

Per format, side by side (best of ``--repeat``):
- floor: a bare loop that reads and deserializes every message of the mapped
  topics with rosbags (``AnyReader`` for bags; for plain MCAP files, which
  AnyReader does not open, mcap's reader + the same rosbags typestore);
- ``open_log(cache=False)``: the whole MissionLog (all tables, issues, stats);
- ``rosbags-dataframe``'s ``get_dataframe`` per topic (what a user would write
  instead), bags only;
- a second, cached ``open_log``.

Then what a cached open costs, part by part (issue 12, D10): hashing the log
itself (its sha256, always computed from the file), loading the cache entry
with its BLAKE2b digests checked, and the same load without the check; the
difference is the verification's cost.

Targets (issue 4): open_log within 1.3x of the floor; a cached open under 0.2 s.

    .venv/bin/python bench/ingest.py [--hours 1] [--workdir DIR] [--repeat 3] [--cache-only]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

from _timing import best_of  # bench/ is on sys.path when a benchmark runs as a script

TOPIC_KEYS: dict[str, list[str]] = {
    **{
        f"/sonar/{p}": ["header.stamp.sec", "range", "min_range", "max_range"]
        for p in ("bow_right", "stern_right", "bow_left", "stern_left")
    },
    "/compass/heading": ["header.stamp.sec", "heading_deg"],
    "/heading/target": ["header.stamp.sec", "heading_deg"],
    "/heading/plan": ["header.stamp.sec", "alpha1_deg", "alpha3_deg", "desired_heading_deg", "status"],
    "/heading/control": ["header.stamp.sec", "error_deg", "yaw_moment_nm", "p_term"],
    "/thrusters/command": ["header.stamp.sec", "thrust_n", "scale", "saturated"],
    "/sim/ground_truth": ["header.stamp.sec", "x_m", "y_m", "heading_deg"],
}


def interleaved(n: int, fns: dict[str, Callable[[], Any]]) -> dict[str, tuple[float, float, Any]]:
    """Run the functions in turn ``n`` times; per function the best wall and CPU seconds and a result.

    On a shared machine the wall clock of two runs minutes apart measures the
    neighbours as much as the code: alternating the contenders and keeping
    the best of each (and the process CPU time) compares them fairly.
    """
    best: dict[str, list[Any]] = {k: [float("inf"), float("inf"), None] for k in fns}
    for _ in range(n):
        for k, fn in fns.items():
            w0, c0 = time.perf_counter(), time.process_time()
            r = fn()
            w, c = time.perf_counter() - w0, time.process_time() - c0
            b = best[k]
            b[0], b[1], b[2] = min(b[0], w), min(b[1], c), r
    return {k: (v[0], v[1], v[2]) for k, v in best.items()}


def make_logs(workdir: Path, hours: float) -> dict[str, Path]:
    from uuvlab.logs.writers import FORMATS, write_log
    from uuvlab.sim.runner import simulate
    from uuvlab.sim.scenarios import get_scenario

    suffix = {"ros1": ".bag", "mcap": ".mcap", "mcap-ros1": ".mcap"}
    paths = {fmt: workdir / f"hours-{hours:g}-{fmt}{suffix.get(fmt, '')}" for fmt in FORMATS}
    if all(p.exists() for p in paths.values()):
        return paths
    t0 = time.perf_counter()
    run = simulate(get_scenario("pool-compass-10hz"), seed=1, duration_s=hours * 3600.0)
    print(f"simulated {len(run.records)} records in {time.perf_counter() - t0:.1f} s")
    for fmt, p in paths.items():
        if not p.exists():
            t0 = time.perf_counter()
            write_log(run.records, p, fmt)
            print(f"wrote {fmt} in {time.perf_counter() - t0:.1f} s")
    return paths


def floor_anyreader(path: Path) -> int:
    from rosbags.highlevel import AnyReader

    from uuvlab.logs.types import typestore

    n = 0
    with AnyReader([path], default_typestore=typestore("ros2")) as reader:
        conns = [c for c in reader.connections if c.topic in TOPIC_KEYS or c.topic == "/uuvlab/config"]
        for conn, _t, data in reader.messages(connections=conns):
            reader.deserialize(data, conn.msgtype)
            n += 1
    return n


def floor_mcap(path: Path) -> int:
    from mcap.reader import make_reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    from rosbags.typesys.msg import normalize_msgtype

    store = get_typestore(Stores.EMPTY)
    n = 0
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        if summary is None:
            raise SystemExit(f"{path}: no MCAP summary")
        typs = {}
        for s in summary.schemas.values():
            typs.update(get_types_from_msg(s.data.decode(), normalize_msgtype(s.name)))
        store.register(typs)
        ros1 = any(c.message_encoding == "ros1" for c in summary.channels.values())
        des = store.deserialize_ros1 if ros1 else store.deserialize_cdr
        for schema, _channel, message in reader.iter_messages():
            if schema is not None:
                des(message.data, normalize_msgtype(schema.name))
            n += 1
    return n


def with_dataframe(path: Path) -> int:
    from rosbags.dataframe import get_dataframe
    from rosbags.highlevel import AnyReader

    from uuvlab.logs.types import typestore

    n = 0
    with AnyReader([path], default_typestore=typestore("ros2")) as reader:
        for topic, keys in TOPIC_KEYS.items():
            if topic in reader.topics:
                n += len(get_dataframe(reader, topic, keys))
    return n


def cache_costs(path: Path, repeat: int) -> tuple[dict[str, tuple[float, float, Any]], int]:
    """Best (wall s, CPU s) of: sha256 of the log, verified entry load, unverified load, whole cached open;
    and the entry's size in bytes. Alternated (``interleaved``), so a busy neighbour hits all four alike."""
    from uuvlab.logs import cache as log_cache
    from uuvlab.logs import open_log, sha256_of

    open_log(path)  # the entry exists
    sha = sha256_of(path)
    key = log_cache.cache_key(sha, None)
    size = sum(f.stat().st_size for f in (log_cache.cache_dir() / key).iterdir())
    got = interleaved(
        repeat,
        {
            "sha256": partial(sha256_of, path),
            "load": partial(log_cache.load, key, path, sha256=sha),
            "unverified": partial(log_cache.load, key, path, sha256=sha, verify=False),
            "open": partial(open_log, path),
        },
    )
    if got["load"][2] is None:
        raise SystemExit(f"{path}: the cache entry did not load")
    return got, size


def print_cache_costs(paths: dict[str, Path], repeat: int) -> None:
    """The cached-open table: hashing the log, the entry load with and without digest checks."""
    print(
        f"\n{'format':<13} {'log MB':>7} {'entry MB':>8} {'sha256 s':>8} {'load s':>7} {'(cpu)':>6} "
        f"{'unverified s':>12} {'(cpu)':>6} {'verify cpu s':>12} {'cached open s':>13} {'(cpu)':>6}"
    )
    for fmt, path in paths.items():
        got, size = cache_costs(path, repeat)
        log_mb = sum(f.stat().st_size for f in ([path] if path.is_file() else path.rglob("*"))) / 1e6
        (hw, _, _), (lw, lc, _), (uw, uc, _), (ow, oc, _) = (got[k] for k in ("sha256", "load", "unverified", "open"))
        print(
            f"{fmt:<13} {log_mb:>7.1f} {size / 1e6:>8.1f} {hw:>8.3f} {lw:>7.3f} {lc:>6.3f} {uw:>12.3f} {uc:>6.3f} "
            f"{lc - uc:>12.3f} {ow:>13.3f} {oc:>6.3f}"
        )
    print(
        "(cached open = sha256 of the log, from the file, + the verified load; verify = the BLAKE2b check of "
        "the entry's files: load - unverified, CPU seconds; best of --repeat, alternating)"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=1.0)
    ap.add_argument("--workdir", type=Path, default=Path(tempfile.gettempdir()) / "uuvlab-bench-ingest")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cache-only", action="store_true", help="only the cached-open costs (no floor comparison)")
    args = ap.parse_args()
    args.workdir.mkdir(parents=True, exist_ok=True)
    os.environ["UUVLAB_CACHE_DIR"] = str(args.workdir / "cache")
    from uuvlab.logs import open_log
    from uuvlab.logs.cache import cache_dir

    paths = make_logs(args.workdir, args.hours)
    if args.cache_only:
        print_cache_costs(paths, args.repeat)
        return
    rows = []
    import shutil

    for fmt, path in paths.items():
        plain_mcap = fmt in ("mcap", "mcap-ros1")
        floor: Callable[[Path], int] = floor_mcap if plain_mcap else floor_anyreader
        got = interleaved(args.repeat, {"floor": partial(floor, path), "open": partial(open_log, path, cache=False)})
        df_s = best_of(1, partial(with_dataframe, path))[0] if not plain_mcap else float("nan")
        shutil.rmtree(cache_dir(), ignore_errors=True)
        open_log(path)  # fills the cache
        cached_s, _ = best_of(args.repeat, partial(open_log, path))
        log = got["open"][2]
        rows.append((fmt, log.meta.message_count, got["floor"][2], got["floor"][:2], got["open"][:2], df_s, cached_s))
    print()
    print(
        f"{'format':<13} {'messages':>9} {'floor s':>8} {'(cpu)':>6} {'floor msg/s':>12} {'open_log s':>10} "
        f"{'(cpu)':>6} {'msg/s':>9} {'ratio':>6} {'cpu ratio':>9} {'dataframe s':>11} {'cached s':>8}"
    )
    for fmt, n, n_floor, (fw, fc), (ow, oc), df_s, cached_s in rows:
        print(
            f"{fmt:<13} {n:>9} {fw:>8.3f} {fc:>6.2f} {n_floor / fw:>12,.0f} {ow:>10.3f} {oc:>6.2f} "
            f"{n / ow:>9,.0f} {ow / fw:>6.2f} {oc / fc:>9.2f} {df_s:>11.3f} {cached_s:>8.3f}"
        )
    print(
        "\ntargets: ratio <= 1.3, cached < 0.2 s  (floor: rosbags deserialize loop over the mapped topics;"
        " best of --repeat, floor and open_log alternating)"
    )
    print_cache_costs(paths, args.repeat)


if __name__ == "__main__":
    main()
