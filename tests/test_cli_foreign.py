"""The command line on logs uuvlab did not write (issue 23): one honest line, the file named once, the next step.

Each log is written for its case (tests/logs/foreign.py, rosbags' writers): a
sonar-only bag with a map naming another compass topic, a bag with no
messages, a headerless turtlesim bag, a helical tracking bag whose only
heading is its ground truth. Every verb exits 0, 1 or 2, never 3, and writes
nothing on stderr but its one-line answer.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.logs import foreign as fx
from uuvlab.cli import main
from uuvlab.logs import parse_map
from uuvlab.logs.guess import HOW, TRUTH_NOTE

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")  # no numpy warning reaches the terminal
MAP_HEADING = HOW.replace("map it", "map the heading")
COMPASS_MAP = '[heading]\ntopic = "/vehicle/compass"\nfield = "data"\nstamp = "log_time"\n'
TURTLE_MAP = f'[heading]\ntopic = "{fx.TURTLE}"\nfield = "theta"\nconvert = "rad_to_deg"\n'


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    got = capsys.readouterr()
    return code, got.out, got.err


def _score(capsys: pytest.CaptureFixture[str], tmp_path: Path, *argv: str) -> tuple[int, str, str]:
    db = tmp_path / "runs.duckdb"
    return _run(capsys, "score", *argv, "--workers", "0", "--db", str(db), "--quiet", "--no-cache")


def _map(tmp_path: Path, name: str, text: str) -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def test_a_sonar_bag_whose_map_names_another_compass(tmp_path, capsys):
    bag = str(fx.write_sonar_only_bag(tmp_path / "sonar.bag"))
    given = _map(tmp_path, "compass.toml", COMPASS_MAP)
    why = f"no compass heading: /vehicle/compass (the topic map's [heading]) is not in the log; {MAP_HEADING}"
    code, out, err = _score(capsys, tmp_path, bag, "--topic-map", given)
    assert (code, err) == (1, "")
    (line,) = [x for x in out.splitlines() if x.startswith("error")]
    assert line == f"error   {bag}: {why}"  # the file once, the topic the map named, the next step
    assert "/compass/heading" not in out
    assert f"ERROR: {why}" in out
    # replay says the same of each missing input, and the next step once
    code, out, err = _run(capsys, "replay", bag, "--topic-map", given)
    assert (code, out) == (2, "")
    assert err == (
        f"uuvlab replay: error: {bag}: cannot replay: no sonar ranges and compass heading in the log "
        "(the topic map has no [ranges] table; /vehicle/compass (the topic map's [heading]) is not in the log; "
        f"{HOW.replace('map it', 'map the ranges and the heading')})\n"
    )


def test_a_bag_with_no_messages_says_so_in_inspect_score_and_replay(tmp_path, capsys):
    bag = str(fx.write_empty_bag(tmp_path / "empty.bag"))
    code, out, err = _run(capsys, "inspect", bag)
    assert (code, err) == (0, "") and "empty:     the log holds no messages: nothing to score, replay or report" in out
    code, out, err = _run(capsys, "inspect", "--verify", bag)
    assert (code, err) == (0, "") and "no-messages: the log holds no messages" in out
    code, out, err = _score(capsys, tmp_path, bag)
    assert (code, err) == (1, "")
    assert f"error   {bag}: the log holds no messages\n" in out and "compass" not in out
    code, out, err = _run(capsys, "replay", bag)
    assert (code, out) == (2, "") and err.endswith("(the log holds no messages)\n") and err.count("\n") == 1


def test_a_headerless_type_is_read_on_log_time_scored_and_reported(tmp_path, capsys):
    bag = str(fx.write_turtlesim_bag(tmp_path / "turtle.bag"))
    given = _map(tmp_path, "turtle.toml", TURTLE_MAP)
    code, out, err = _run(capsys, "inspect", "--verify", "--topic-map", given, bag)
    assert (code, err) == (0, "")
    assert "time base: log time; /turtle1/pose: turtlesim/msg/Pose has no header stamp: log time used" in out
    assert "AttributeError" not in out and "undecodable" not in out
    code, out, err = _score(capsys, tmp_path, bag, "--topic-map", given, "--target-deg", "30")
    assert (code, err) == (0, "") and f"scored  {bag}: std " in out
    # report takes the map too: without it the log has no heading, one line, exit 2
    html = tmp_path / "turtle.html"
    code, out, err = _run(capsys, "report", bag, "--html", str(html), "--target-deg", "30")
    assert (code, out) == (2, "")
    assert err == f"uuvlab report: error: {bag}: no compass heading: no topic of the log fits; {MAP_HEADING}\n"
    code, out, err = _run(capsys, "report", bag, "--topic-map", given, "--html", str(html), "--target-deg", "30")
    assert (code, err) == (0, "") and out.startswith(f"wrote {html}") and html.stat().st_size > 0
    assert f"--topic-map {given}" in html.read_text(encoding="utf-8")  # the manifest's command makes it again


def test_a_tracking_bag_takes_its_ground_truth_not_the_mpc_error(tmp_path, capsys):
    bag = str(fx.write_tracking_bag(tmp_path / "helix", duration_s=6.0))
    code, out, err = _run(capsys, "inspect", "--verify", bag)
    assert (code, err) == (0, "")
    assert f"# guessed: heading: {fx.GROUND_TRUTH} (" in out and TRUTH_NOTE in out
    assert "not taken: /bluerov2/mpc/error (named as an error or residual, not a heading)" in out
    assert 'topic = "/bluerov2/mpc/error"' not in out
    assert "thrusters: thrust command (normalised, -1..1)" in out
    # the suggested map says why, above the table it suggests, and reads back as that map
    code, out, err = _run(capsys, "inspect", "--suggest-map", bag)
    assert (code, err) == (0, "")
    said = f"# guessed: heading: {fx.GROUND_TRUTH} ("
    assert f"{said}" in out and out.index(said) < out.index(f'[heading]\ntopic = "{fx.GROUND_TRUTH}"')
    (h,) = parse_map(out).for_signal("heading")
    assert h.topic == fx.GROUND_TRUTH
    code, out, err = _score(capsys, tmp_path, bag)
    assert code in (0, 1) and err == ""
    html = tmp_path / "helix.html"
    code, out, err = _run(capsys, "report", bag, "--html", str(html))
    assert (code, err) == (0, "")
    page = html.read_text(encoding="utf-8")
    assert "Ground truth is mapped, but a pose gives no lateral offset without the tunnel" in page
    assert "not a simulated run" not in page and "thrust command (normalised, -1..1)" in page
