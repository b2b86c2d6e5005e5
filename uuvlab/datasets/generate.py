"""Writing the sample datasets: simulate, write, read back, score (``python -m uuvlab.datasets``).

Every log is written beside its final name and moved into place only when
complete; an old log of the same name is replaced. Figures come from the log
as read back, not from the simulator's records.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from uuvlab.atomic import write_text_atomic
from uuvlab.logs.contract import GroundTruth
from uuvlab.onboard.topics import GROUND_TRUTH_TOPIC
from uuvlab.sim.runner import SimRun, simulate
from uuvlab.sim.scenarios import Scenario, get_scenario

from .catalogue import DATASETS, FROM_S, RATE_STUDY, RATE_STUDY_SCALES, Dataset
from .readme import number, render_campaign, render_readme


def _place(staged: Path, final: Path) -> None:
    """Move a finished log into place, replacing an older one of that name."""
    if final.is_dir() and not final.is_symlink():
        old = final.with_name(final.name + ".old")
        os.replace(final, old)
        os.replace(staged, final)
        shutil.rmtree(old)
    else:
        os.replace(staged, final)


def _score(path: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """Figures over the default window (first arrival within 2 deg) and from ``FROM_S`` on."""
    from uuvlab.logs import open_log
    from uuvlab.metrics import Window, score_run

    log = open_log(path, cache=False)
    return score_run(log).figures, score_run(log, window=Window.from_time(FROM_S)).figures


def _late_ground_truth(run: SimRun) -> list[GroundTruth]:
    """The ground truth of the second half of the run: where a settled vehicle is judged."""
    gt = [r.message for r in run.topic(GROUND_TRUTH_TOPIC) if isinstance(r.message, GroundTruth)]
    return gt[len(gt) // 2 :]


def _late_lateral_max(run: SimRun) -> float:
    """Max |ground-truth lateral offset| over the second half of the run."""
    return max(abs(g.lateral_offset_m) for g in _late_ground_truth(run))


def _yaw_rate_std_late(run: SimRun) -> float:
    """Std of the true yaw rate over the second half (deg/s): the limit-cycle size."""
    return float(np.std([g.yaw_rate_dps for g in _late_ground_truth(run)]))


def _write(run: SimRun, final: Path, fmt: str, compression: str | None) -> None:
    from uuvlab.logs.writers import write_log

    final.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=final.parent, prefix=".staging-") as tmp:
        staged = Path(tmp) / final.name
        write_log(run.records, staged, fmt, compression=compression)
        _place(staged, final)


def _size(path: Path) -> int:
    if path.is_dir():
        return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())
    return path.stat().st_size


def generate(
    root: Path, out: TextIO = sys.stdout, datasets: Sequence[Dataset] = DATASETS, study: bool = True
) -> list[dict[str, Any]]:
    """Write ``datasets`` under ``root``, score each, and write ``root/README.md``.

    ``study=False`` skips the compass-rate study (and its README section).
    """
    rows: list[dict[str, Any]] = []
    for ds in datasets:
        scenario = get_scenario(ds.scenario)
        run = simulate(scenario, duration_s=ds.duration_s)
        final = root / ds.folder / ds.filename
        _write(run, final, ds.fmt, ds.compression)
        fig, fig_from = _score(final)
        row: dict[str, Any] = dict(
            ds=ds,
            scenario=run.scenario,
            messages=len(run.records),
            size=_size(final),
            fig=fig,
            fig_from=fig_from,
            late_lateral_m=_late_lateral_max(run),
        )
        rows.append(row)
        print(
            f"{final}: {len(run.records)} messages, {row['size'] / 1e3:.0f} kB, max|e| "
            f"{number(fig['max_abs_deviation_deg'])} mean {number(fig['mean_deviation_deg'])} "
            f"std {number(fig['std_deviation_deg'])}",
            file=out,
            flush=True,
        )
    for folder in sorted({ds.folder for ds in datasets}):
        write_text_atomic(
            root / folder / "campaign.toml", render_campaign(folder, [ds for ds in datasets if ds.folder == folder])
        )
    results = rate_study(out) if study else []
    write_text_atomic(root / "README.md", render_readme(rows, results))
    return rows


def rate_study(out: TextIO = sys.stdout) -> list[dict[str, Any]]:
    """Table 5 at each compass rate (and 10 Hz with a smaller output_scale), scored from written logs."""
    results = []
    with tempfile.TemporaryDirectory(prefix="uuvlab-rates-") as tmp:
        cases: list[tuple[Scenario, str]] = []
        for name, rates in RATE_STUDY:
            base = get_scenario(name)
            for rate in rates:
                cases.append((replace(base, compass_rate_hz=rate), "Table 5"))
            for scale in RATE_STUDY_SCALES:
                sc = replace(
                    base,
                    compass_rate_hz=10.0,
                    controller_overrides=base.controller_overrides + (("pid.output_scale", scale),),
                )
                cases.append((sc, f"Table 5, output_scale {scale:g}"))
        for i, (sc, gains) in enumerate(cases):
            run = simulate(sc, duration_s=75.0)
            path = Path(tmp) / f"run-{i}.mcap"
            _write(run, path, "mcap", None)
            _arrival, fig = _score(path)
            results.append(
                dict(
                    scenario=sc,
                    gains=gains,
                    fig=fig,
                    yaw_rate_std=_yaw_rate_std_late(run),
                    late_lateral_m=_late_lateral_max(run),
                )
            )
            print(
                f"rate study: {sc.name} {sc.compass_rate_hz:g} Hz {gains}: std {number(fig['std_deviation_deg'])}",
                file=out,
                flush=True,
            )
    return results


_DESCRIPTION = "Regenerate the committed sample datasets and their README."


def main(argv: Sequence[str] | None = None) -> int:
    """Regenerate the datasets (default root: ./datasets)."""
    parser = argparse.ArgumentParser(prog="python -m uuvlab.datasets", description=_DESCRIPTION)
    parser.add_argument("root", nargs="?", default="datasets", help="output folder (default: datasets)")
    args = parser.parse_args(argv)
    from uuvlab.errors import UuvlabError

    try:
        generate(Path(args.root))
    except UuvlabError as err:
        print(f"datasets: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
