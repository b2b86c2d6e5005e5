"""Fig. 12's analogue: the paths of the paper-mode Cases I-III, written to docs/paper-paths.png.

Usage: .venv/bin/python scripts/plot_paper_paths.py [OUT.png]

Runs the three paper-mode scenarios (uuvlab.sim, deterministic) and plots the
ground-truth lateral offset from the tunnel axis against the distance along it,
with the walls (R = 3.25 m) and the paper's +-0.1 m band.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from uuvlab.logs.contract import GROUND_TRUTH_TOPIC
from uuvlab.onboard.messages import GroundTruth
from uuvlab.sim import get_scenario, simulate

CASES = (
    ("paper-case-1", "Case I: 1 m left, heading 25° left"),
    ("paper-case-2", "Case II: 1 m right, heading 15° left"),
    ("paper-case-3", "Case III: near the axis, heading 10° left"),
)


def main(out: Path) -> None:
    """Simulate the three cases and write the figure (atomically)."""
    fig, axes = plt.subplots(1, 3, figsize=(12, 4.2), sharey=True)
    for ax, (name, title) in zip(axes, CASES):
        run = simulate(get_scenario(name))
        gt = [r.message for r in run.topic(GROUND_TRUTH_TOPIC) if isinstance(r.message, GroundTruth)]
        station = [g.station_m - gt[0].station_m for g in gt]
        lateral = [g.lateral_offset_m for g in gt]
        half = run.scenario.half_width_m
        ax.axhspan(-0.1, 0.1, color="tab:green", alpha=0.15, label="±0.1 m")
        ax.axhline(0.0, color="k", lw=0.6, ls="--", label="tunnel axis")
        ax.axhline(half, color="0.3", lw=2)
        ax.axhline(-half, color="0.3", lw=2, label="walls (R = 3.25 m)")
        ax.plot(station, lateral, color="tab:blue", lw=1.6, label="UUV path (ground truth)")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("distance along the axis (m)")
        ax.set_ylim(-half - 0.3, half + 0.3)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("lateral offset, + right (m)")
    axes[0].legend(loc="lower right", fontsize=7)
    fig.suptitle("Paper mode (section 4.2): 1 m/s, sonar every 0.1 s, R = 3.25 m, p = 10 m", fontsize=11)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    staged = out.with_name(f".{out.name}.tmp.png")
    fig.savefig(staged, dpi=110)
    os.replace(staged, out)
    print(out)


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[1] / "docs" / "paper-paths.png")
