"""The panel's figure builders on a real resim result: one trace per run, the heading drawn
continuous across north, the Table 6 frame in the result's order."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from uuvlab.logs import open_log
from uuvlab.plots import resim as figs
from uuvlab.resim import resim

CASE1 = Path(__file__).resolve().parents[2] / "datasets" / "paper" / "case-1.bag"


def test_figures_and_tables_of_a_result() -> None:
    result = resim(open_log(CASE1, cache=False), {"pid.kp": 0.8})
    heading = figs.overlay_figure(result, "heading")
    assert [t.name for t in heading.data] == [figs.RUN_STYLE[r][0] for r in ("recorded", "baseline", "whatif")]
    y = np.asarray(heading.data[0].y, dtype=float)
    assert np.max(np.abs(np.diff(y))) < 10.0  # case 1 starts at 350 deg and crosses north: no 360 jumps
    assert y.max() > 360.0
    deviation = figs.overlay_figure(result, "deviation")
    assert np.allclose(
        np.asarray(deviation.data[2].y, dtype=float)[:5], result.whatif.series()["heading"]["deviation_deg"][:5]
    )
    path = figs.path_figure(result)
    assert len(path.data) == 3  # ground truth of all three runs (a simulator log records it)
    table = figs.table6_frame(result)
    assert table["std e (deg)"].tolist() == [
        result.table6()[r]["std_deviation_deg"] for r in ("recorded", "baseline", "whatif")
    ]
    assert figs.model_frame(result).empty  # a recorded scenario: no identified model
