"""The shareable report of a one-hour log: its size (< 5 MB, issue 16) and the time to build it.

Makes (once, reused with --keep) a one-hour pool-case-1 simulation as MCAP, builds
its ``uuvlab report`` (the log read once before, so the time is the report's own:
replay, score, figures, page) and prints the page's size in three parts: Plotly's
bundle as embedded (gzip + base64), the figures and tables, and the whole. The
baseline it is compared with, measured in the same run: the same figures written
by Plotly itself (``include_plotlyjs=True`` once, the plain 4.8 MB bundle), which is
what a report without the compressed bundle would weigh.

    .venv/bin/python bench/report.py [--hours 1] [--keep DIR] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from _timing import best_of  # bench/ is on sys.path when a benchmark runs as a script

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

LIMIT_BYTES = 5_000_000


def make_log(folder: Path, hours: float) -> Path:
    """A long closed-loop run written by the simulator (kept between runs when --keep is given)."""
    path = folder / f"pool-case-1-{hours:g}h.mcap"
    if path.exists():
        return path
    from uuvlab.logs.writers import write_log
    from uuvlab.sim.runner import simulate
    from uuvlab.sim.scenarios import get_scenario

    t0 = time.perf_counter()
    write_log(simulate(get_scenario("pool-case-1"), duration_s=hours * 3600.0).records, path, "mcap")
    print(f"made {path.name} ({path.stat().st_size / 1e6:.0f} MB) in {time.perf_counter() - t0:.0f} s")
    return path


def plain_plotly_bytes(html: str) -> int:
    """The same figures as Plotly writes them with its plain bundle embedded once (the baseline)."""
    import json
    import re

    import plotly.io as pio
    from plotly.offline import get_plotlyjs

    specs = re.findall(r'class="uuvlab-figure" data-target="[^"]+">(.*?)</script>', html, re.S)
    divs = [
        pio.to_html(pio.from_json(s.replace("<\\/", "</")), include_plotlyjs=False, full_html=False)
        for s in specs
        if json.loads(s.replace("<\\/", "</"))
    ]
    return len(get_plotlyjs().encode()) + sum(len(d.encode()) for d in divs)


def main() -> int:
    """Build the report of a one-hour log; 0 when it is under 5 MB."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=1.0)
    parser.add_argument("--keep", type=Path, help="folder to keep the generated log in (reused next time)")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    folder = args.keep or Path(tempfile.mkdtemp(prefix="uuvlab-bench-report-"))
    folder.mkdir(parents=True, exist_ok=True)
    os.environ.setdefault("UUVLAB_CACHE_DIR", str(folder / "cache"))
    log_path = make_log(folder, args.hours)

    from uuvlab.logs.open import open_log
    from uuvlab.report.build import build_report
    from uuvlab.report.page import BUNDLE_ID, plotly_bundle_b64

    open_log(log_path)  # read once: the log layer's cache holds it, as for a second report
    plotly_bundle_b64()  # compressed once per process
    best_s, report = best_of(args.repeat, lambda: build_report(log_path))
    whole = len(report.html.encode())
    bundle = len(plotly_bundle_b64())
    rest = len(report.html.split(f'id="{BUNDLE_ID}"', 1)[0].encode())
    plain = plain_plotly_bytes(report.html)
    print(f"log: {log_path.name}, {args.hours:g} h, {log_path.stat().st_size / 1e6:.0f} MB")
    print(f"build_report: best {best_s:.2f} s of {args.repeat} (cached log; replay, score, {report.figures} figures)")
    print(
        f"report: {whole / 1e6:.2f} MB = Plotly bundle {bundle / 1e6:.2f} MB (gzip + base64) "
        f"+ figures and tables {rest / 1e6:.2f} MB  (target < 5 MB)"
    )
    print(f"baseline, the same figures by Plotly with its plain bundle: {plain / 1e6:.2f} MB")
    ok = whole < LIMIT_BYTES
    print("PASS" if ok else "MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
