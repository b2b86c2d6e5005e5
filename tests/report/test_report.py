"""``uuvlab report``: the page's content, manifest, anonymising, PDF and refusals, on dataset logs."""

from __future__ import annotations

import hashlib
import re
import zlib
from datetime import UTC, datetime

import pytest
from plotly.offline import get_plotlyjs

from uuvlab.cli import main
from uuvlab.logs.open import open_log
from uuvlab.report.build import build_report

from .conftest import CASE1, REPO, Made

# datasets/README.md, row `paper/case-1.bag` (written by `make datasets`): max |e|, mean e, std e (deg)
CASE1_TABLE6 = ("10.04", "1.03", "1.83")
URL = re.compile(r"https?://", re.I)


def test_the_one_bundle_is_the_installed_plotly(plain: Made) -> None:
    assert plain.bundle_js == get_plotlyjs()
    assert plain.text.count("uuvlab-plotly-bundle") == 2  # the element and the loader's lookup


def test_no_url_outside_the_plotly_bundle(plain: Made) -> None:
    assert URL.search(plain.outside_bundle) is None, URL.search(plain.outside_bundle)
    assert "<link" not in plain.outside_bundle and " src=" not in plain.outside_bundle


def test_manifest_names_the_log_by_its_bytes(plain: Made) -> None:
    runs = plain.manifest["runs"]
    assert runs[0]["name"] == "case-1.bag" and runs[0]["role"] == "reported"
    assert runs[0]["sha256"] == hashlib.sha256(plain.log.read_bytes()).hexdigest()
    assert runs[1]["name"] == "case-2.mcap" and runs[1]["role"] == "compared"
    assert runs[1]["sha256"] == hashlib.sha256((plain.log.parent / "case-2.mcap").read_bytes()).hexdigest()
    assert plain.manifest["uuvlab_version"] == "0.1.0"
    assert runs[0]["thresholds"]["max_std_deviation_deg"] == 3.0  # datasets/paper/campaign.toml
    assert runs[0]["window"]["describe"] == "from first arrival within 2 deg"
    assert runs[0]["config"]["pid"]["kp"] == open_log(plain.log).controller_config().pid.kp
    cmd = plain.manifest["command"]
    assert cmd.startswith(f"uuvlab report {plain.log} --compare ") and "--pdf" in cmd
    assert runs[0]["path"] == str(plain.log)


def test_table6_card_and_verdict(plain: Made) -> None:
    card = plain.text.split("id='table6'", 1)[1].split("</section>", 1)[0]
    cells = re.findall(r"<td class=num>([^<]*)</td>", card)
    assert [f"{float(c):.2f}" for c in cells[:3]] == list(CASE1_TABLE6)
    assert "Result: PASS" in card
    assert "IDENTICAL: re-run with the recorded config" in plain.text
    # the Mission page's: its main figure (heading, deviation, alpha3, offset), histogram, ranges, thrusts,
    # path; and the compare overlay
    assert plain.text.count('class="uuvlab-figure"') == 6


def test_runs_side_by_side(plain: Made) -> None:
    part = plain.text.split("id='compare'", 1)[1].split("</section>", 1)[0]
    rows = re.findall(r"<tr><td>(case-[12][^<]*)</td><td class=num>([^<]*)</td>", part)
    # datasets/README.md: max |e| of case-1 10.04, of case-2 1.99
    assert [(n, f"{float(v):.2f}") for n, v in rows[:2]] == [("case-1.bag", "10.04"), ("case-2.mcap", "1.99")]


def test_start_is_the_logs_first_stamp(plain: Made) -> None:
    meta = open_log(plain.log).meta
    run = plain.manifest["runs"][0]
    assert run["start_ns"] == meta.start_ns
    assert datetime.fromisoformat(run["start_utc"]) == datetime.fromtimestamp(meta.start_ns // 10**6 / 1e3, UTC)


def test_anonymise_drops_paths_and_absolute_times(plain: Made, anonymous: Made) -> None:
    meta = open_log(anonymous.log).meta
    start_utc = plain.manifest["runs"][0]["start_utc"]
    private = [str(anonymous.log.parent), str(meta.start_ns), str(meta.end_ns), start_utc[:19]]
    for text in private:
        assert text in plain.text  # the plain report holds them: the check below can fail
        assert text not in anonymous.outside_bundle, text
    run = anonymous.manifest["runs"][0]
    assert not {"path", "start_ns", "end_ns", "start_utc"} & set(run)
    assert run["name"] == "run" and run["sha256"] == plain.manifest["runs"][0]["sha256"]
    assert "case-1.bag" not in anonymous.outside_bundle  # the run is named by its alias, everywhere
    assert anonymous.manifest["command"] == "uuvlab report run --html anonymous.html --anonymise"


def test_same_inputs_same_bytes(anonymous: Made) -> None:
    again = build_report(anonymous.log, anonymise=True, command=anonymous.manifest["command"])
    assert again.html == anonymous.text


def _line_segments(pdf: bytes) -> int:
    """``x y l`` (line-to) operators in the PDF's Flate content streams: the figures' drawn lines."""
    n = 0
    for m in re.finditer(rb"stream\r?\n(.*?)\r?\nendstream", pdf, re.S):
        try:
            n += len(re.findall(rb"[-\d.]+ [-\d.]+ l\b", zlib.decompress(m.group(1))))
        except zlib.error:
            continue  # not a Flate stream (a font, an image)
    return n


def test_pdf_is_printed_with_its_figures_drawn(plain: Made) -> None:
    data = plain.html_path.with_suffix(".pdf").read_bytes()
    assert data.startswith(b"%PDF-") and b"%%EOF" in data[-1024:]
    assert len(re.findall(rb"/Type\s*/Page\b", data)) >= 2
    # the figures' lines are in the print (thousands of segments; the same page printed with its
    # Plotly bundle broken, the figures undrawn, has about a dozen: the tables' rules)
    assert _line_segments(data) > 1000


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["{logs}", "--html", "{out}"], "holds 2 logs; a report is about one log"),
        (["{logs}/case-1.bag", "--html", "{logs}/case-1.bag"], "is the input"),
        (["{logs}/case-1.bag", "--html", "{logs}/no/such/r.html"], "does not exist"),
        (["{work}/notalog.txt", "--html", "{out}"], "notalog.txt"),
    ],
)
def test_refusals_are_one_line_exit_2(work, capsys, args, message) -> None:
    (work / "notalog.txt").write_text("hello\n")
    before = (work / "logs" / "case-1.bag").read_bytes()
    out = work / "refused.html"
    argv = [a.format(logs=work / "logs", out=out, work=work) for a in args]
    assert main(["report", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and err.startswith("uuvlab report: error: ")
    assert not out.exists()
    assert (work / "logs" / "case-1.bag").read_bytes() == before


def test_anonymised_page_with_a_stamp_left_is_refused(work) -> None:
    from uuvlab.report.build import check_anonymous
    from uuvlab.report.content import gather
    from uuvlab.report.errors import ReportError

    run = gather(work / "logs" / CASE1.name)
    later = run.log.meta.start_ns + 5 * 10**9  # an input stamp 5 s into the log: not the start itself
    check_anonymous(f"<p>at t = 5.000 s</p><p>{later - 10**15}</p>", [run], "x")  # far from the log: kept
    with pytest.raises(ReportError, match=f"would still hold the stamp {later}"):
        check_anonymous(f"<p>input stamped {later} ns</p>", [run], "x")


@pytest.mark.parametrize(
    "log",
    ["pool-campaign/07-dropout-burst", "pool-campaign/02-case2-right"],  # rosbag2 sqlite3, rosbag2 mcap
)
def test_anonymise_other_formats(log) -> None:
    from .conftest import DATASETS

    report = build_report(DATASETS / log, anonymise=True)
    assert str(DATASETS) not in report.html
    assert report.manifest["runs"][0]["name"] == "run"  # an alias: a file name can be a date and time
    assert log.split("/")[-1] not in report.html.split('id="uuvlab-plotly-bundle"')[0]


def test_a_log_that_cannot_be_replayed_is_still_reported(work, capsys) -> None:
    # an ArduSub dive (provenance: tests/data/ardusub/README.md): compass and target, no sonar to replay
    log = REPO / "tests" / "data" / "ardusub" / "small.BIN"
    out = work / "ardusub.html"
    assert main(["report", str(log), "--html", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert "Not replayed: " in text and "no sonar ranges in the log" in text
    # flown in MANUAL: no heading controller, so the report says NOT EVALUATED and why (issue 23)
    assert "Table 6: heading deviation" in text and "Result: NOT EVALUATED" in text
    assert "Not evaluated: no heading controller engaged anywhere in the log: MANUAL" in text
    run = Made(out, log, text).manifest["runs"][0]
    assert run["replay_verdict"] == "NOT REPLAYED" and run["sha256"] == hashlib.sha256(log.read_bytes()).hexdigest()
    # no empty plots: main figure (heading and deviation rows only), thrusts; no histogram (nothing is in
    # the window of a run not evaluated), no ranges, no path
    assert text.count('class="uuvlab-figure"') == 2


def test_a_heading_only_log_is_reported_against_the_target_given(work, capsys) -> None:
    from tests.logs.gazebo import write_imu_only  # a ROS 2 bag written with rosbags: an IMU, nothing else

    bag = write_imu_only(work / "imu-only", 59.0, 4.0)
    out = work / "imu.html"
    assert main(["report", str(bag), "--html", str(out)]) == 2
    assert "--target-deg" in capsys.readouterr().err  # the one line says how to give one
    assert main(["report", str(bag), "--html", str(out), "--target-deg", "60"]) == 0
    made = Made(out, bag, out.read_text(encoding="utf-8"))
    card = made.text.split("id='table6'", 1)[1].split("</section>", 1)[0]
    # compass 59 deg against a 60 deg target: e_h = -1 deg at every reading
    assert re.findall(r"<td class=num>([^<]*)</td>", card)[:3] == ["1.000", "-1.000", "0.000"]
    run = made.manifest["runs"][0]
    assert run["target"] == "given: fixed 60 deg" and run["replay_verdict"] == "NOT REPLAYED"
    assert made.manifest["command"].endswith("--target-deg 60")
