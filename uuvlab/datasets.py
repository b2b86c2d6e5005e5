"""The committed sample datasets: ``python -m uuvlab.datasets [ROOT]`` (``make datasets``).

Every dataset is a named scenario with a fixed seed, written by
``uuvlab.logs.writers`` in a chosen format, read back with ``uuvlab.logs.open_log``
and scored with ``uuvlab.metrics.score_run`` (Table 6 over the default window:
from the first compass reading within 2 deg of the target to the end). The
script also measures what Table 5's gains do at each compass rate. It writes
``ROOT/README.md`` with all the figures, so the README always matches the logs.

Regeneration is deterministic in content (same records, same decoded
messages). Each log is written beside its final name and moved into place
only when complete; an old log of the same name is replaced.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from uuvlab.sim.runner import SimRun, simulate
from uuvlab.sim.scenarios import Scenario, get_scenario


@dataclass(frozen=True)
class Dataset:
    """One committed log: where, which scenario, which format."""

    folder: str
    filename: str
    scenario: str
    fmt: str
    compression: str | None = None
    duration_s: float | None = None
    case: str | None = None
    expected: str = "pass"


DATASETS: tuple[Dataset, ...] = (
    Dataset("paper", "case-1.bag", "paper-case-1", "ros1", "bz2", case="I"),
    Dataset("paper", "case-2.mcap", "paper-case-2", "mcap", "zstd", case="II"),
    Dataset("paper", "case-3", "paper-case-3", "ros2-mcap", "zstd", case="III"),
    Dataset("pool-campaign", "01-case1-left.bag", "pool-case-1", "ros1", "bz2", 60.0, case="I"),
    Dataset("pool-campaign", "02-case2-right", "pool-case-2", "ros2-mcap", "zstd", 60.0, case="II"),
    Dataset("pool-campaign", "03-case3-axis.mcap", "pool-case-3", "mcap", "zstd", 60.0, case="III"),
    Dataset(
        "pool-campaign", "04-compass-10hz.mcap", "pool-compass-10hz", "mcap", "zstd", 60.0, case="II", expected="fail"
    ),
    Dataset("pool-campaign", "05-calm.bag", "pool-calm", "ros1", "bz2", 60.0),
    Dataset("pool-campaign", "06-cross-current.bag", "pool-cross-current", "ros1", "bz2", 60.0),
    Dataset("pool-campaign", "07-dropout-burst", "pool-dropout-burst", "ros2-sqlite3", "zstd-message", 50.0),
    Dataset("pool-campaign", "08-dead-probe.mcap", "pool-dead-probe", "mcap", "zstd", 60.0),
    Dataset("pool-campaign", "09-compass-bias", "pool-compass-bias", "ros2-mcap", "zstd", 60.0),
    Dataset("pool-campaign", "10-uncompensated-temperature.bag", "pool-uncompensated-temperature", "ros1", "bz2", 60.0),
    Dataset("pool-campaign", "11-paper-rule", "pool-paper-rule", "ros2-sqlite3", "zstd-message", 60.0),
    Dataset("pool-campaign", "12-recorder-jitter", "pool-recorder-jitter", "ros2-mcap", "zstd", 60.0),
    Dataset("pool-campaign", "13-bend.mcap", "tunnel-bend", "mcap", "zstd", 90.0),
)

#: campaign.toml of each folder (``uuvlab score``): the evaluation window, None for the default.
#: The pool campaign is judged from 20 s on, as the paper reads its pool runs.
CAMPAIGN_WINDOW_FROM_S: dict[str, float | None] = {"paper": None, "pool-campaign": 20.0}

#: The compass-rate study: scenario and the rates it is run at (and one output_scale run).
RATE_STUDY = (("pool-calm", (10.0, 20.0, 50.0)), ("pool-case-2", (10.0, 20.0, 50.0)))
RATE_STUDY_SCALES = (0.5, 0.75)

_TABLE6_PAPER = {
    "paper-case-1": (5.925, 1.049, 1.829),
    "paper-case-2": (4.428, 1.688, 1.512),
    "paper-case-3": (4.583, -1.081, 1.249),
}


def _place(staged: Path, final: Path) -> None:
    """Move a finished log into place, replacing an older one of that name."""
    if final.is_dir() and not final.is_symlink():
        old = final.with_name(final.name + ".old")
        os.replace(final, old)
        os.replace(staged, final)
        shutil.rmtree(old)
    else:
        os.replace(staged, final)


#: The paper's own reading of its pool runs: "stable near the target heading after about 20 s".
FROM_S = 20.0


def _score(path: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """Figures over the default window (first arrival within 2 deg) and from ``FROM_S`` on."""
    from uuvlab.logs import open_log
    from uuvlab.metrics import Window, score_run

    log = open_log(path, cache=False)
    return score_run(log).figures, score_run(log, window=Window.from_time(FROM_S)).figures


def _late_lateral_max(run: SimRun) -> float:
    """Max |ground-truth lateral offset| over the second half of the run."""
    from uuvlab.logs.contract import GROUND_TRUTH_TOPIC

    gt = [r.message for r in run.topic(GROUND_TRUTH_TOPIC)]
    half = gt[len(gt) // 2 :]
    return max(abs(g.lateral_offset_m) for g in half)


def _yaw_rate_std_late(run: SimRun) -> float:
    """Std of the true yaw rate over the second half (deg/s): the limit-cycle size."""
    from uuvlab.logs.contract import GROUND_TRUTH_TOPIC

    gt = [r.message for r in run.topic(GROUND_TRUTH_TOPIC)]
    return float(np.std([g.yaw_rate_dps for g in gt[len(gt) // 2 :]]))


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


def _f(value: Any, digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def generate(
    root: Path, out: TextIO = sys.stdout, datasets: Sequence[Dataset] = DATASETS, study: bool = True
) -> list[dict[str, Any]]:
    """Write ``datasets`` under ``root``, score each, and write ``root/README.md``.

    ``study=False`` skips the compass-rate study (and its README section).
    """
    rows = []
    for ds in datasets:
        scenario = get_scenario(ds.scenario)
        run = simulate(scenario, duration_s=ds.duration_s)
        final = root / ds.folder / ds.filename
        _write(run, final, ds.fmt, ds.compression)
        fig, fig_from = _score(final)
        row = dict(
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
            f"{_f(fig['max_abs_deviation_deg'])} mean {_f(fig['mean_deviation_deg'])} "
            f"std {_f(fig['std_deviation_deg'])}",
            file=out,
            flush=True,
        )
    for folder in sorted({ds.folder for ds in datasets}):
        _write_text(
            root / folder / "campaign.toml", render_campaign(folder, [ds for ds in datasets if ds.folder == folder])
        )
    results = rate_study(out) if study else []
    _write_text(root / "README.md", render_readme(rows, results))
    return rows


def render_campaign(folder: str, datasets: Sequence[Dataset]) -> str:
    """campaign.toml for one folder: name, window, and case / target / expected verdict per run."""
    lines = [
        "# Generated by `make datasets` (uuvlab.datasets): do not edit.",
        "# Expected verdicts are by design: the 10 Hz compass run limit-cycles (std > 3 deg).",
        f'name = "{folder}"',
    ]
    start = CAMPAIGN_WINDOW_FROM_S.get(folder)
    if start is not None:
        lines += ["", "[window]", 'kind = "from"', f"start_s = {start!r}"]
    for ds in datasets:
        sc = get_scenario(ds.scenario)
        lines += ["", f'[runs."{ds.filename}"]']
        if ds.case:
            lines.append(f'case = "{ds.case}"')
        if not (sc.target_changes or sc.target_follows_axis):
            lines.append(f"target_deg = {float(sc.target_heading_deg)!r}")
        lines.append(f'expected = "{ds.expected}"')
    return "\n".join(lines) + "\n"


def _write_text(path: Path, text: str) -> None:
    """Write a text file whole or not at all."""
    staged = path.with_name(f".{path.name}.tmp")
    staged.write_text(text)
    os.replace(staged, path)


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
                f"rate study: {sc.name} {sc.compass_rate_hz:g} Hz {gains}: std {_f(fig['std_deviation_deg'])}",
                file=out,
                flush=True,
            )
    return results


def _current_text(sc: Scenario) -> str:
    if sc.current_cross_mps == 0 and sc.current_variation_mps == 0 and sc.current_along_mps == 0:
        return "none"
    text = f"{sc.current_cross_mps:g}"
    if sc.current_variation_mps:
        text += f" ± {sc.current_variation_mps:g} ({sc.current_period_s:g} s)"
    return text + " m/s"


def render_readme(rows: Sequence[dict[str, Any]], study: Sequence[dict[str, Any]]) -> str:
    """The datasets README: what each log is, and its figures."""
    lines = [
        "# Sample datasets",
        "",
        "Made by the simulator (`uuvlab.sim`) through the real onboard controller, written by",
        "`uuvlab.logs.writers`. **Generated file: do not edit.** Regenerate with `make datasets`",
        "(`python -m uuvlab.datasets`); the content is deterministic (fixed seeds), so a",
        "regeneration decodes to the same messages. Provenance of every log: the scenario named in",
        "its row (`uuvlab simulate --list`) and the `scenario` entry of its `/uuvlab/config`.",
        "",
        "Topics: the vehicle contract (DESIGN.md section 4) plus `/sim/ground_truth` at the compass",
        "rate. Header stamps are sensor time; log time is the receive time (stamp + 2 ms transport;",
        "outputs 1 ms after their input arrived). Probe readings outside their window are `+inf`",
        "(nothing within `max_range`) or `-inf` (closer than `min_range`), as REP 117 has it; a",
        "dropped or dead probe publishes nothing.",
        "",
        "Each folder has a `campaign.toml` (case, target and expected verdict per run) for",
        "`uuvlab score datasets/pool-campaign`: the pool campaign is judged from 20 s on, and its",
        "10 Hz run is expected to fail (std > 3 deg, see the compass-rate study below).",
        "",
        "Table 6 figures are `uuvlab.metrics.score_run` on the log as read back by `uuvlab.logs.open_log`:",
        "e = wrap180(compass heading - target heading), one sample per compass reading, from the first",
        "reading within 2 deg of the target to the end; std is the population std (ddof = 0).",
        '"late |lat|" is the largest ground-truth distance from the tunnel axis over the second half',
        "of the run. Paper Table 6 (pool): max 5.925 / 4.428 / 4.583, mean 1.049 / 1.688 / -1.081,",
        "std 1.829 / 1.512 / 1.249 deg (Cases I-III).",
        "",
        f'Columns "from {FROM_S:g} s" are the same figures from {FROM_S:g} s on (the paper: "stable near the',
        'target heading after about 20 s"), so runs that start off the axis are compared on their',
        "settled part too.",
        "",
        "| log | format | scenario | what it is | s | compass Hz | current (cross) | messages | kB | "
        "max \\|e\\| deg | mean e deg | std e deg | window from s | "
        f"max \\|e\\| from {FROM_S:g} s | mean e from {FROM_S:g} s | std e from {FROM_S:g} s | late \\|lat\\| m |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        ds, sc, fig = row["ds"], row["scenario"], row["fig"]
        fmt = ds.fmt + (f" ({ds.compression})" if ds.compression else "")
        lines.append(
            f"| `{ds.folder}/{ds.filename}` | {fmt} | `{sc.name}` | {sc.description} | {sc.duration_s:g} | "
            f"{sc.compass_rate_hz:g} | {_current_text(sc)} | {row['messages']} | {row['size'] / 1e3:.0f} | "
            f"{_f(fig['max_abs_deviation_deg'])} | {_f(fig['mean_deviation_deg'])} | "
            f"{_f(fig['std_deviation_deg'])} | {_f(fig['window_start_s'], 1)} | "
            f"{_f(row['fig_from']['max_abs_deviation_deg'])} | {_f(row['fig_from']['mean_deviation_deg'])} | "
            f"{_f(row['fig_from']['std_deviation_deg'])} | {row['late_lateral_m']:.3f} |"
        )
    total = sum(row["size"] for row in rows)
    lines += [
        "",
        f"Total size: {total / 1e6:.1f} MB.",
        "",
        "Paper mode (`datasets/paper/`) is section 4.2: surge pinned at 1 m/s, sonar frames every",
        "0.1 s, R = 3.25 m, p = 10 m, noise-free sensors; the yaw still follows Eq. 8 under the PID",
        "(compass at 20 Hz, see below). Its heading figures include the approach (the vehicle",
        "points at the aim point 10 m ahead until it is on the axis), so they are not Table 6's",
        "pool figures; the pool runs are.",
        "",
        "What the runs show:",
        "",
        "- Runs that start off the axis carry the approach in the default window: the planner",
        "  points the bow at the aim point p = 10 m ahead, so the heading sits about",
        "  atan(offset / p) off the target (5.7 deg for 1 m) until the vehicle is on the axis,",
        "  plus the overshoot of the first turn. From 20 s on, the 20 Hz pool runs with a weak",
        '  current land in or near Table 6\'s range (compare the "from 20 s" columns).',
        "- A cross current c at speed u leaves a steady offset of about p·c/u from the axis",
        "  (`06-cross-current`: 0.06 m/s at 0.48 m/s -> about 1.2 m): the planner has no",
        "  integral action on the lateral offset; the heading crabs into the current (mean e < 0).",
        "- A compass bias shifts mean e by about the bias while the path is unchanged: the planner",
        "  steers by the walls (desired = compass + alpha3).",
        "- An uncompensated temperature scales all four ranges alike: alpha1 and the two-sided",
        "  offset barely change, one-sided planning (from R) would.",
        "",
    ]
    if study:
        lines += _study_section(study)
    return "\n".join(lines)


def _study_section(study: Sequence[dict[str, Any]]) -> list[str]:
    """The compass-rate study as README lines."""
    lines = [
        "## Table 5 gains and the compass rate",
        "",
        "The same scenario run with the compass (and so the PID) at 10, 20 and 50 Hz, Table 5 gains",
        "(error in deg, moment in N·m) against the BlueROV2 yaw model (M_psi = 0.59 kg·m², quadratic",
        "yaw damping only); then at 10 Hz with `pid.output_scale` (the documented knob; the default",
        'config stays the paper\'s). "yaw-rate std" is the std of the true yaw rate over the second',
        f"half: a settled vehicle has almost none, a limit cycle a lot. 75 s runs; Table 6 figures from {FROM_S:g} s.",
        "",
        "| scenario | compass Hz | gains | max \\|e\\| deg | mean e deg | std e deg | yaw-rate std deg/s | "
        "late \\|lat\\| m | thruster saturation share |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for res in study:
        sc, fig = res["scenario"], res["fig"]
        lines.append(
            f"| `{sc.name}` | {sc.compass_rate_hz:g} | {res['gains']} | {_f(fig['max_abs_deviation_deg'])} | "
            f"{_f(fig['mean_deviation_deg'])} | {_f(fig['std_deviation_deg'])} | {res['yaw_rate_std']:.1f} | "
            f"{res['late_lateral_m']:.3f} | {_f(fig['saturation_share'])} |"
        )
    lines += [
        "",
        "Reading: at 10 Hz the Table 5 loop is linearly unstable against this model (the derivative",
        "gain alone, kd·T/M_psi = 10.0 N·m·s/rad × 0.1 s / 0.59 kg·m² = 1.7, is close to the discrete",
        "limit of 2, and the one-sample delay tips it over), so it settles into a limit cycle",
        'bounded by the 34.2 N·m yaw limit: larger than "small". At 20 Hz and 50 Hz it is calm.',
        "Halving the output (`output_scale` 0.5) makes 10 Hz calm too.",
        "",
    ]
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    """Regenerate the datasets (default root: ./datasets)."""
    parser = argparse.ArgumentParser(prog="python -m uuvlab.datasets", description=__doc__.splitlines()[0])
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
