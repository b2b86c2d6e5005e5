"""Every dashboard figure reads without colour vision alone: a title, axis titles with units, the palette.

The builders run on a real dataset log (datasets/paper/case-1.bag, scored and
replayed by uuvlab) and on a hand-made scoreboard. The palette is checked
against Okabe & Ito's published hex values written out here, not against the
module's own constant; PASS / FAIL must differ by symbol and by text too.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import plotly.graph_objects as go
import pytest

from uuvlab.logs import open_log
from uuvlab.metrics.score import score_run
from uuvlab.plots import campaign as cplots
from uuvlab.plots import mission, timeline
from uuvlab.plots import replay as rplots
from uuvlab.replay.api import replay

CASE1 = Path(__file__).resolve().parents[2] / "datasets" / "paper" / "case-1.bag"
#: Okabe & Ito (2008), "Color Universal Design", the eight colours; and one grey for reference marks.
OKABE_ITO = {"#000000", "#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7"}
ALLOWED = OKABE_ITO | {"#7F7F7F", "WHITE", "RGBA(0,0,0,0)"}
COUNTS = {"samples", "scored runs"}  # axes that count things: no unit


@pytest.fixture(scope="module")
def figures() -> dict[str, go.Figure]:
    log = open_log(CASE1)
    score = score_run(log)
    rep = replay(log, overrides={"planner.planning_distance_m": 5.0})
    dev = score.deviation
    aligned = {n: rep.aligned[n.split(".")[0]] for n in rplots.DEFAULT_SIGNALS}
    runs = pd.DataFrame(
        {
            "status": ["ok", "ok"],
            "passed": [True, False],
            "run_key": ["a.bag", "b.bag"],
            "max_abs_deviation_deg": [2.0, 9.0],
            "mean_deviation_deg": [0.1, 1.0],
            "std_deviation_deg": [0.5, 4.0],
        }
    )
    tl = timeline.timeline_figure(dev, log.plan, log.ground_truth, window_start_s=10.0, paper=True)
    assert tl is not None
    return {
        "timeline": tl,
        "heading": mission.heading_figure(dev),
        "heading_only": mission.heading_only_figure(log.heading),
        "deviation": mission.deviation_figure(dev),
        "histogram": mission.histogram_figure(dev),
        "alpha3": mission.alpha3_figure(log.plan),
        "ranges": mission.ranges_figure(log.ranges),
        "lateral": mission.lateral_figure(log.plan, log.ground_truth),
        "path": mission.path_figure(log.ground_truth, 2.0),
        "thrust": mission.thrust_figure(log.control, log.thrusters, max_thrust_n=45.0),
        "overlays": rplots.overlays_figure(aligned, 1.0),
        "distributions": cplots.distributions_figure(runs),
    }


def _axes(fig: go.Figure) -> list[tuple[str, str]]:
    """(axis name, title) of every x / y axis a trace is drawn on; a shared time axis (``matches``)
    carries its title once, on the axis it matches (the bottom row's)."""
    used = set()
    for t in fig.data:
        used.add("xaxis" + (t.xaxis or "x")[1:])
        used.add("yaxis" + (t.yaxis or "y")[1:])
    out = []
    for a in sorted(used):
        shared = fig.layout[a].matches
        titled = a[0] + "axis" + shared[1:] if shared else a
        out.append((a, fig.layout[titled].title.text or ""))
    return out


def _colours(fig: go.Figure) -> set[str]:
    out: set[str] = set()

    def add(c: object) -> None:
        if isinstance(c, str):
            out.add(c.replace(" ", "").upper())
        elif isinstance(c, list | tuple):
            for x in c:
                add(x)

    for t in fig.data:
        for part in ("line", "marker"):
            obj = getattr(t, part, None)
            if obj is not None:
                add(getattr(obj, "color", None))
        add(getattr(t, "fillcolor", None))
    for s in fig.layout.shapes:
        add(s.fillcolor)
        add(s.line.color)
    return out


@pytest.mark.parametrize(
    "name",
    [
        "timeline",
        "heading",
        "heading_only",
        "deviation",
        "histogram",
        "alpha3",
        "ranges",
        "lateral",
        "path",
        "thrust",
        "overlays",
        "distributions",
    ],
)
def test_title_axis_titles_with_units_and_palette(figures, name):
    fig = figures[name]
    assert (fig.layout.title.text or "").strip(), name
    assert fig.data, name
    for axis, title in _axes(fig):
        assert title.strip(), (name, axis)
        if axis.startswith("yaxis") and title not in COUNTS:
            assert "(" in title and title.endswith(")"), (name, axis, title)  # a unit in brackets
        if axis.startswith("xaxis") and title not in COUNTS:
            assert title in (
                "time (s)",
                "distance along the tunnel (m)",
                "deviation e_h (deg)",
                "deviation in window (deg)",
            ), (
                name,
                title,
            )
    assert _colours(fig) <= ALLOWED, (name, _colours(fig) - ALLOWED)


def test_pass_and_fail_differ_by_symbol_and_text_not_only_colour(figures):
    points = [t for t in figures["distributions"].data if t.type == "scatter"]
    assert points
    for t in points:
        symbols = dict(zip(t.text, t.marker.symbol))
        assert symbols == {"a.bag (PASS)": "circle", "b.bag (FAIL)": "x"}
    assert "PASS" in figures["distributions"].layout.title.text and "FAIL" in figures["distributions"].layout.title.text


def test_paper_figure_numbers_only_when_asked(figures):
    log = open_log(CASE1)
    dev = score_run(log).deviation
    foreign = timeline.timeline_figure(dev, log.plan, log.ground_truth)
    assert foreign is not None
    texts = [a.text for a in foreign.layout.annotations] + [foreign.layout.title.text]
    assert not any("Fig." in t for t in texts)
    assert any("(Fig. 16)" in a.text for a in figures["timeline"].layout.annotations)
