"""Ingestion throughput of ``open_log`` on a one-hour mission log, per format (issue 15).

The log: the simulator's ``paper-case-1`` scenario for an hour (20 Hz
compass, 10 Hz sonar per probe, plan, control, thrusters and ground truth:
~468k messages), written by ``uuvlab.logs.writers`` in every format.

Per format, alternated, best of ``--repeat``, each measurement in a fresh
child process (so its peak RSS is its own, ``resource.getrusage``):
- raw: rosbags' ``AnyReader.messages()`` over every connection with no
  deserialization (for plain MCAP, which AnyReader does not open, mcap's
  ``make_reader(...).iter_messages()``): the floor of walking the file;
- ``open_log(cache=False)``: the whole MissionLog (all tables, issues, stats).

Printed beside them: the file size, the decoded tables' size
(``DataFrame.memory_usage(deep=True)``) and open_log's peak RSS.
Targets (issue 15): open_log <= 1.0x raw on ROS 1, ROS 2 mcap and ROS 2
sqlite3, <= 0.5x on plain MCAP; peak RSS <= 1.5x the decoded tables + 64 MB.

Then what a cached open costs, part by part (issue 12, D10): hashing the log
itself (its sha256, computed from the file once per process), loading the
cache entry with its CRC-32 digests checked, and the same load without the
check; the difference is the verification's cost. The reopen (``open_log``
of a log this process has hashed: the digest known by inode, size, mtime
and ctime) is timed as the median of 10 (target < 50 ms), and the entry
formats compared: the tables read back from Parquet (lz4) and from Arrow
IPC memory-mapped, median of 10 each.

    .venv/bin/python bench/ingest.py [--hours 1] [--workdir DIR] [--repeat 3] [--cache-only]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

#: the formats compared with their floor, and whose floor is mcap's reader
FLOOR_FORMATS = ("ros1", "ros2-mcap", "ros2-sqlite3", "mcap")
TARGET = {"ros1": 1.0, "ros2-mcap": 1.0, "ros2-sqlite3": 1.0, "mcap": 0.5, "mcap-ros1": 0.5}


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


def make_logs(workdir: Path, hours: float, scenario: str = "paper-case-1") -> dict[str, Path]:
    from uuvlab.logs.writers import FORMATS, write_log
    from uuvlab.sim.runner import simulate
    from uuvlab.sim.scenarios import get_scenario

    suffix = {"ros1": ".bag", "mcap": ".mcap", "mcap-ros1": ".mcap"}
    paths = {fmt: workdir / f"{scenario}-{hours:g}h-{fmt}{suffix.get(fmt, '')}" for fmt in FORMATS}
    if all(p.exists() for p in paths.values()):
        return paths
    t0 = time.perf_counter()
    run = simulate(get_scenario(scenario), seed=1, duration_s=hours * 3600.0)
    print(f"simulated {len(run.records)} records in {time.perf_counter() - t0:.1f} s")
    for fmt, p in paths.items():
        if not p.exists():
            t0 = time.perf_counter()
            write_log(run.records, p, fmt)
            print(f"wrote {fmt} in {time.perf_counter() - t0:.1f} s")
    return paths


def raw_anyreader(path: Path) -> int:
    """rosbags' walk of every message, no deserialization."""
    from rosbags.highlevel import AnyReader

    from uuvlab.logs.types import typestore

    n = 0
    with AnyReader([path], default_typestore=typestore("ros2")) as reader:
        for _ in reader.messages():
            n += 1
    return n


def raw_mcap(path: Path) -> int:
    """mcap's reader over every message (plain MCAP: AnyReader does not open it), no deserialization."""
    from mcap.reader import make_reader

    n = 0
    with path.open("rb") as f:
        for _ in make_reader(f).iter_messages():
            n += 1
    return n


def _tables_bytes(log: Any) -> int:
    return int(sum(df.memory_usage(deep=True, index=True).sum() for df in log.tables.values()))


#: a small log opened first in every child: the process's own memory (interpreter, pandas, pyarrow,
#: rosbags' typestores, first-use imports) is measured there, so the peak over it is what the big log costs
WARM = Path(__file__).resolve().parent.parent / "datasets" / "paper" / "case-1.bag"


def child(what: str, path: Path, fmt: str) -> None:
    """One measurement in this (fresh) process: prints a JSON line of wall, CPU, peak RSS, counts."""
    if what == "open":
        from uuvlab.logs import open_log

        open_log(WARM, cache=False)
        fn: Callable[[], Any] = partial(open_log, path, cache=False)
    else:
        fn = partial(raw_mcap if fmt in ("mcap", "mcap-ros1") else raw_anyreader, path)
        fn_warm = raw_anyreader if WARM.suffix == ".bag" else raw_mcap
        fn_warm(WARM)
    warm_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    w0, c0 = time.perf_counter(), time.process_time()
    got = fn()
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # KiB on Linux
    out = {"wall": wall, "cpu": cpu, "rss": rss, "warm_rss": warm_rss}
    if what == "open":
        out |= {"n": got.meta.message_count, "tables": _tables_bytes(got), "issues": len(got.issues)}
    else:
        out["n"] = got
    print(json.dumps(out))


def measure(what: str, path: Path, fmt: str) -> dict[str, float]:
    """Run ``child`` in a new interpreter and return what it printed."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", what, "--format", fmt, str(path)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
    got: dict[str, float] = json.loads(proc.stdout.strip().splitlines()[-1])
    return got


def size_of(path: Path) -> int:
    return sum(f.stat().st_size for f in ([path] if path.is_file() else path.rglob("*")) if f.is_file())


def verdict(ok: bool) -> str:
    return "OK" if ok else "MISSED"


def compare_floor(paths: dict[str, Path], repeat: int) -> None:
    """The raw-vs-open_log table (alternating fresh processes, best of ``repeat``).

    Two verdicts per format: speed (open_log / raw against the target) and
    memory, the issue's own figure (open_log's absolute peak RSS against
    1.5 x the tables + 64 MB) beside the same peak over what the process
    held before the log (interpreter, numpy, pandas + pyarrow, rosbags).
    """
    print(
        f"\n{'format':<13} {'messages':>9} {'file MB':>8} {'raw s':>7} {'(cpu)':>6} {'open_log s':>10} {'(cpu)':>6} "
        f"{'ratio':>6} {'cpu ratio':>9} {'target':>6} {'speed':>6} {'tables MB':>9} {'RSS limit':>9} "
        f"{'peak RSS MB':>11} {'abs':>6} {'baseline':>8} {'over base':>9} {'over':>6}"
    )
    for fmt, path in paths.items():
        best: dict[str, dict[str, float]] = {}
        for _ in range(repeat):
            for what in ("raw", "open"):
                got = measure(what, path, fmt)
                if what not in best or got["wall"] < best[what]["wall"]:
                    best[what] = {**got, "rss": min(got["rss"], best.get(what, got)["rss"])}
        r, o = best["raw"], best["open"]
        ratio = o["wall"] / r["wall"]
        limit = 1.5 * o["tables"] + (64 << 20)
        over = o["rss"] - o["warm_rss"]

        print(
            f"{fmt:<13} {int(o['n']):>9} {size_of(path) / 1e6:>8.1f} {r['wall']:>7.3f} {r['cpu']:>6.2f} "
            f"{o['wall']:>10.3f} {o['cpu']:>6.2f} {ratio:>6.2f} {o['cpu'] / r['cpu']:>9.2f} {TARGET[fmt]:>6.1f} "
            f"{verdict(ratio <= TARGET[fmt]):>6} {o['tables'] / 1e6:>9.1f} {limit / 1e6:>9.1f} "
            f"{o['rss'] / 1e6:>11.1f} {verdict(o['rss'] <= limit):>6} {o['warm_rss'] / 1e6:>8.1f} {over / 1e6:>9.1f} "
            f"{verdict(over <= limit):>6}",
            flush=True,
        )
    print(
        "(raw: AnyReader.messages() without deserializing, mcap's iter_messages for plain MCAP; each run a fresh "
        "process, raw and open_log alternating, best of --repeat; open_log's CPU includes its sha256 thread. "
        "RSS limit = 1.5 x tables + 64 MB (issue 15); abs = the absolute peak RSS against it (the issue's figure); "
        "baseline = the RSS after opening a small log first in the same process (the interpreter, numpy, "
        "pandas with pyarrow, rosbags: ~100 MB of it is importing pandas); over base = peak - baseline, "
        "against the same limit)"
    )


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


def median_of(n: int, fn: Callable[[], Any]) -> tuple[float, float]:
    """Median wall and CPU seconds of ``n`` runs of ``fn``."""
    import statistics

    walls, cpus = [], []
    for _ in range(n):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return statistics.median(walls), statistics.median(cpus)


def entry_formats(path: Path) -> dict[str, tuple[float, float, int]]:
    """Median (wall, CPU) of reading the log's tables back as Parquet-lz4 and as mapped Arrow IPC; bytes each."""
    import pyarrow as pa
    import pyarrow.feather as feather
    import pyarrow.parquet as pq

    from uuvlab.logs import open_log

    tables = {n: pa.Table.from_pandas(df, preserve_index=False) for n, df in open_log(path).tables.items()}
    out = {}
    with tempfile.TemporaryDirectory() as d:
        for name, t in tables.items():
            pq.write_table(t, f"{d}/{name}.parquet", compression="lz4")
            feather.write_feather(t, f"{d}/{name}.arrow", compression="uncompressed")

        def parquet() -> None:
            for name in tables:
                pq.read_table(f"{d}/{name}.parquet").to_pandas()

        def arrow_ipc() -> None:
            for name in tables:
                with pa.memory_map(f"{d}/{name}.arrow") as src:
                    pa.ipc.open_file(src).read_all().to_pandas(split_blocks=True)

        for fmt, fn in (("parquet-lz4", parquet), ("arrow-ipc-mmap", arrow_ipc)):
            size = sum(os.path.getsize(f"{d}/{n}.{fmt.split('-')[0]}") for n in tables)
            out[fmt] = (*median_of(10, fn), size)
    return out


def print_reopen(paths: dict[str, Path]) -> None:
    """Median of 10 cached reopens per format (digest known in this process), and the entry formats."""
    from uuvlab.logs import open_log

    print(f"\n{'format':<13} {'reopen ms':>9} {'(cpu)':>6}   entry formats: median ms (cpu) and MB of the tables")
    for fmt, path in paths.items():
        open_log(path)  # the entry exists, and this process knows the log's digest
        w, c = median_of(10, partial(open_log, path))
        formats = entry_formats(path)
        shown = "  ".join(f"{k} {fw * 1e3:.1f} ({fc * 1e3:.1f}) {b / 1e6:.1f} MB" for k, (fw, fc, b) in formats.items())
        print(f"{fmt:<13} {w * 1e3:>9.1f} {c * 1e3:>6.1f}   {shown}  {'OK' if w < 0.05 else 'MISSED'}", flush=True)
    print("(reopen: open_log of a cached log whose digest this process knows, median of 10; target < 50 ms)")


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
        "(cached open = open_log again in this process: the verified load, the sha256 known from its first open; verify = the CRC-32 check of "
        "the entry's files: load - unverified, CPU seconds; best of --repeat, alternating)"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=1.0)
    ap.add_argument("--scenario", default="paper-case-1")
    ap.add_argument("--workdir", type=Path, default=Path(tempfile.gettempdir()) / "uuvlab-bench-ingest")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--formats", default=",".join(FLOOR_FORMATS), help="comma-separated formats to compare")
    ap.add_argument("--cache-only", action="store_true", help="only the cached-open costs (no floor comparison)")
    ap.add_argument("--child", choices=("raw", "open"), help=argparse.SUPPRESS)
    ap.add_argument("--format", help=argparse.SUPPRESS)
    ap.add_argument("path", nargs="?", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.child, args.path, args.format)
        return
    args.workdir.mkdir(parents=True, exist_ok=True)
    os.environ["UUVLAB_CACHE_DIR"] = str(args.workdir / "cache")
    paths = make_logs(args.workdir, args.hours, args.scenario)
    chosen = {f: paths[f] for f in args.formats.split(",")}
    if not args.cache_only:
        compare_floor(chosen, args.repeat)
    print_cache_costs(chosen, args.repeat)
    print_reopen(chosen)


if __name__ == "__main__":
    main()
