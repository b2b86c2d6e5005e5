"""Campaign scoring throughput: 20 generated one-hour logs, 1 and 2 Dask workers.

Targets (issue 6): speed-up of at least 1.7x from 1 to 2 workers on this
2-core machine, and scoring within 1.2x of the bare read of the same logs.
Baseline measured in the same run: the bare read (``open_log`` of each log,
one after the other, no cache) of the same 20 files. The log layer's cache is
off everywhere (``cache=False``), so every pass reads every file.

The logs are generated once into a temporary folder (or ``--keep DIR``, reused
when it already holds them): two one-hour paper-mode simulations, each written
ten times with all times shifted by k seconds, so the 20 files are distinct
(their own sha256) but equally heavy.

    .venv/bin/python bench/campaign.py [--runs 20] [--hours 1] [--keep DIR]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import sys
import tempfile
import time
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from uuvlab.logs.contract import Message
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

SCENARIOS = ("paper-case-1", "paper-case-2")


def _shift(message: Message, k_ns: int) -> Message:
    """The message with every stamp moved by ``k_ns`` (0 stays 0: "none")."""
    changes: dict[str, Any] = {}
    for f in dataclasses.fields(message):
        if not f.name.endswith("_ns"):
            continue
        v = getattr(message, f.name)
        if isinstance(v, int) and v:
            changes[f.name] = v + k_ns
        elif isinstance(v, tuple):
            changes[f.name] = tuple(x + k_ns if x else x for x in v)
    return dataclasses.replace(message, **changes)


def _generate(job: tuple[str, float, list[tuple[int, str]]]) -> list[str]:
    from uuvlab.logs.contract import Record
    from uuvlab.logs.writers import write_log
    from uuvlab.sim.runner import simulate
    from uuvlab.sim.scenarios import get_scenario

    scenario, hours, outputs = job
    records = simulate(get_scenario(scenario), duration_s=hours * 3600.0).records
    done = []
    for k, path in outputs:
        k_ns = k * 1_000_000_000
        shifted = (Record(r.topic, r.log_time_ns + k_ns, _shift(r.message, k_ns)) for r in records)
        write_log(shifted, path, "ros1")
        done.append(path)
    return done


def generate(folder: Path, runs: int, hours: float) -> list[Path]:
    """The benchmark logs (made in 2 processes unless already there)."""
    paths = [folder / f"hour{i:02d}.bag" for i in range(runs)]
    if all(p.exists() for p in paths):
        return paths
    jobs = []
    for j, scenario in enumerate(SCENARIOS):
        outs = [(i, str(paths[i])) for i in range(j, runs, len(SCENARIOS)) if not paths[i].exists()]
        if outs:
            jobs.append((scenario, hours, outs))
    with ProcessPoolExecutor(max_workers=2) as pool:
        list(pool.map(_generate, jobs))
    return paths


def bare_read(paths: list[Path]) -> tuple[float, float]:
    """Wall and CPU seconds of reading every log once, in this process."""
    from uuvlab.logs import open_log

    t0, c0 = time.perf_counter(), time.process_time()
    for p in paths:
        open_log(p, cache=False)
    return time.perf_counter() - t0, time.process_time() - c0


def score(paths: list[Path], workers: int, db: Path) -> tuple[float, dict[str, float]]:
    """Wall seconds of scoring ``paths`` with ``workers`` into ``db``, and the workers' summed timings."""
    from uuvlab.campaign.plan import plan_campaign
    from uuvlab.campaign.runner import run_campaign
    from uuvlab.campaign.store import ResultStore

    tasks = plan_campaign([str(p) for p in paths], "bench", cache=False)
    t0 = time.perf_counter()
    with ResultStore(db) as store:
        result = run_campaign(tasks, store, workers=workers, progress=False)
        wall = time.perf_counter() - t0
        runs = store.runs("bench")
    assert result.scored == len(paths) and result.failed == 0, result
    return wall, {k: float(runs[k].sum()) for k in ("hash_s", "read_s", "score_s", "cpu_s")}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--hours", type=float, default=1.0)
    parser.add_argument("--keep", type=Path, help="folder to keep (and reuse) the generated logs in")
    args = parser.parse_args()
    folder = args.keep or Path(tempfile.mkdtemp(prefix="uuvlab-bench-"))
    folder.mkdir(parents=True, exist_ok=True)
    try:
        t0 = time.perf_counter()
        paths = generate(folder, args.runs, args.hours)
        size_mb = sum(p.stat().st_size for p in paths) / 1e6
        print(
            f"{len(paths)} logs of {args.hours:g} h ({size_mb:.0f} MB, ROS 1) ready in {time.perf_counter() - t0:.0f} s "
            f"in {folder}"
        )
        work = Path(tempfile.mkdtemp(prefix="uuvlab-bench-db-"))
        try:
            # The machine is shared: the bare read is measured before and after the scoring
            # passes, and the scoring cost is compared with their mean.
            print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores", flush=True)
            base_before, base_cpu = bare_read(paths)
            print(
                f"baseline: bare read of the {len(paths)} logs, one process: {base_before:.1f} s wall, "
                f"{base_cpu:.1f} s CPU ({len(paths) / base_before:.3f} runs/s)",
                flush=True,
            )
            walls, cpus = {}, {}
            for workers in (1, 2):
                wall, parts = score(paths, workers, work / f"w{workers}.duckdb")
                walls[workers] = wall
                busy = parts["hash_s"] + parts["read_s"] + parts["score_s"]
                cpus[workers] = parts["cpu_s"]
                print(
                    f"{workers} worker(s): {wall:.1f} s wall (cluster start included), {len(paths) / wall:.3f} runs/s; "
                    f"worker time: reading {100 * parts['read_s'] / busy:.1f} %, hashing "
                    f"{100 * parts['hash_s'] / busy:.1f} %, computing metrics {100 * parts['score_s'] / busy:.1f} %; "
                    f"worker CPU {parts['cpu_s']:.1f} s; load average {os.getloadavg()[0]:.2f}",
                    flush=True,
                )
            base_after, _ = bare_read(paths)
            base = (base_before + base_after) / 2
            print(f"baseline again after the scoring passes: {base_after:.1f} s (mean {base:.1f} s)")
            speedup = walls[1] / walls[2]
            cost = walls[1] / base
            print(f"speed-up 1 -> 2 workers: {speedup:.2f}x (target >= 1.7x) {'OK' if speedup >= 1.7 else 'MISSED'}")
            print(
                f"scoring with 1 worker / bare read: {cost:.2f}x wall, {cpus[1] / base_cpu:.2f}x CPU "
                f"(target <= 1.2x) {'OK' if cost <= 1.2 else 'MISSED'}"
            )
            print(
                "(the machine is shared: with a load average above the core count the wall figures, "
                "the speed-up above all, measure the neighbours too; the CPU ratio does not)"
            )
        finally:
            shutil.rmtree(work, ignore_errors=True)
    finally:
        if args.keep is None:
            shutil.rmtree(folder, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
