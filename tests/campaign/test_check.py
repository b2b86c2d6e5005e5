"""``uuvlab check``: the golden-log regression gate, on the real datasets."""

from __future__ import annotations

import hashlib
import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from uuvlab.cli import main
from uuvlab.logs import open_log
from uuvlab.replay import replay

DATASETS = Path(__file__).resolve().parents[2] / "datasets"
PAPER = DATASETS / "paper"


def _suite(path: Path) -> ET.Element:
    """The one testsuite of a JUnit file, its required elements and attributes checked."""
    root = ET.parse(path).getroot()
    suites = [root] if root.tag == "testsuite" else root.findall("testsuite")
    assert root.tag in ("testsuite", "testsuites") and len(suites) == 1
    suite = suites[0]
    for attr in ("name", "tests", "failures", "errors"):
        assert suite.get(attr) is not None, attr
    cases = suite.findall("testcase")
    assert int(suite.get("tests", "")) == len(cases)
    assert int(suite.get("failures", "")) == sum(c.find("failure") is not None for c in cases)
    assert int(suite.get("errors", "")) == sum(c.find("error") is not None for c in cases)
    for case in cases:
        assert case.get("name") and case.get("classname")
        for bad in case.findall("failure") + case.findall("error"):
            assert bad.get("message")
    return suite


def _read_by_junitparser(path: Path) -> list[tuple[str, bool]]:
    """(name, passed) per testcase as junitparser, the library CI plugins use, reads the file."""
    from junitparser import JUnitXml

    xml = JUnitXml.fromfile(str(path))
    return [(case.name, case.is_passed) for suite in xml for case in suite]


def test_datasets_pass(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out.xml"
    out.write_text("stale")  # a CI artifact: replaced
    assert main(["check", str(DATASETS), "--junit", str(out)]) == 0
    suite = _suite(out)
    cases = suite.findall("testcase")
    assert len(cases) == 16 and suite.get("failures") == "0" and suite.get("errors") == "0"
    names = {c.get("name") for c in cases}
    assert {"paper/case-1.bag", "paper/case-3", "pool-campaign/13-bend.mcap"} <= names
    assert "16 of 16 passed" in capsys.readouterr().out
    read = _read_by_junitparser(out)
    assert len(read) == 16 and all(ok for _, ok in read)


def test_what_if_diverges(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, summary = tmp_path / "out.xml", tmp_path / "sum.md"
    code = main(["check", str(PAPER), "--set", "pid.kp=0.6", "--junit", str(out), "--summary", str(summary)])
    assert code == 1
    text = capsys.readouterr().out
    cases = {c.get("name"): c for c in _suite(out).findall("testcase")}
    assert set(cases) == {"case-1.bag", "case-2.mcap", "case-3"}
    for name, case in cases.items():
        d = replay(open_log(PAPER / name), overrides={"pid.kp": 0.6}).first_divergence
        assert d is not None
        failure = case.find("failure")
        assert failure is not None
        message = failure.get("message", "")
        for part in (f"{d.table}.{d.signal}", f"t={d.t_s:.3f} s from start", repr(d.recorded), repr(d.rerun), d.input):
            assert part in message, (part, message)
        assert f"::error file={PAPER / name}," in text
    assert text.count("::error file=") == 3
    assert sorted(_read_by_junitparser(out)) == [("case-1.bag", False), ("case-2.mcap", False), ("case-3", False)]
    assert "0 of 3 passed" in summary.read_text()


def _copy_paper(tmp_path: Path) -> Path:
    folder = tmp_path / "logs"
    folder.mkdir()
    shutil.copy(PAPER / "case-1.bag", folder / "case-1.bag")
    shutil.copy(PAPER / "case-2.mcap", folder / "case-2.mcap")
    return folder


def test_exception_without_reason_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = _copy_paper(tmp_path)
    (folder / "check.toml").write_text('[logs."case-1.bag"]\ntolerance = 2.5\n')
    out = tmp_path / "out.xml"
    assert main(["check", str(folder), "--set", "pid.kp=0.6", "--junit", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "check.toml" in err and 'logs."case-1.bag"' in err and "reason" in err
    assert not out.exists()


def test_declared_exceptions_pass_and_are_listed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = _copy_paper(tmp_path)
    what_if = replay(open_log(folder / "case-2.mcap"), overrides={"pid.kp": 0.6})
    diverging = [s.name for s in what_if.signals if s.first_divergence is not None]
    assert "control.p_term" in diverging
    ignore = ", ".join(f'"{s}"' for s in diverging)
    (folder / "check.toml").write_text(
        '[logs."case-1.bag"]\nreason = "kp retuned to 0.6 (PR 12)"\ntolerance = 2.5\n\n'
        f'[logs."case-2.mcap"]\nreason = "yaw path reworked"\nignore = [{ignore}]\n\n'
        '[logs."gone.bag"]\nreason = "stale entry"\nnothing_to_compare = true\n'
    )
    out, summary = tmp_path / "out.xml", tmp_path / "sum.md"
    code = main(["check", str(folder), "--set", "pid.kp=0.6", "--junit", str(out), "--summary", str(summary)])
    assert code == 0
    text = capsys.readouterr().out
    assert _suite(out).get("failures") == "0"
    md = summary.read_text()
    for needle in ("kp retuned to 0.6 (PR 12)", "tolerance *=2.5", "yaw path reworked", "ignore control.p_term"):
        assert needle in md and needle in text
    assert "matched no checked log" in md and "gone.bag" in text
    assert "WITHIN_TOLERANCE" in text and "IDENTICAL" in text


def test_unknown_signal_in_check_toml(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = _copy_paper(tmp_path)
    (folder / "check.toml").write_text('[logs."case-1.bag"]\nreason = "x"\nignore = ["control.nope"]\n')
    assert main(["check", str(folder)]) == 2
    assert "control.nope" in capsys.readouterr().err


# --- --json and --baseline -----------------------------------------------------------------

CASE1 = PAPER / "case-1.bag"


def _json_of(tmp_path: Path, name: str, *args: str) -> tuple[int, dict]:
    out = tmp_path / name
    code = main(["check", str(CASE1), "--json", str(out), *args])
    return code, json.loads(out.read_text())


def test_json_holds_each_logs_finding(tmp_path: Path) -> None:
    code, doc = _json_of(tmp_path, "clean.json")
    assert code == 0 and doc["format"] == "uuvlab-check" and doc["version"] == 1
    (entry,) = doc["logs"]
    assert entry["name"] == "case-1.bag" and entry["status"] == "PASS" and entry["verdict"] == "IDENTICAL"
    assert entry["sha256"] == hashlib.sha256(CASE1.read_bytes()).hexdigest()
    code, doc = _json_of(tmp_path, "kp.json", "--set", "pid.kp=0.6")
    d = replay(open_log(CASE1), overrides={"pid.kp": 0.6}).first_divergence
    assert code == 1 and d is not None
    first = doc["logs"][0]["first_divergence"]
    assert (first["table"], first["signal"], first["t_s"], first["rerun"]) == (d.table, d.signal, d.t_s, d.rerun)


def _baseline(tmp_path: Path, edit=None) -> Path:
    """The --json of case-1 under pid.kp=0.6 (its first divergence edited by ``edit``)."""
    path = tmp_path / "baseline.json"
    assert main(["check", str(CASE1), "--set", "pid.kp=0.6", "--json", str(path)]) == 1
    if edit is not None:
        doc = json.loads(path.read_text())
        edit(doc["logs"][0]["first_divergence"])
        path.write_text(json.dumps(doc))
    return path


def _check_against(baseline: Path, tmp_path: Path, *args: str) -> tuple[int, str]:
    out = tmp_path / "vs.xml"
    code = main(["check", str(CASE1), "--baseline", str(baseline), "--junit", str(out), *args])
    (case,) = _suite(out).findall("testcase")
    bad = case.find("failure")
    return code, "PASS" if bad is None else bad.get("message", "")


def test_baseline_accepts_the_same_divergence_and_fails_a_worse_one(tmp_path: Path, capsys) -> None:
    base = _baseline(tmp_path)
    assert _check_against(base, tmp_path, "--set", "pid.kp=0.6") == (0, "PASS")
    assert "[same: baseline FAIL DIVERGED" in capsys.readouterr().out
    # the same place, another re-run value: the code does something else there
    code, msg = _check_against(base, tmp_path, "--set", "pid.kp=0.9")
    assert code == 1 and "[worse:" in msg and "re-ran to 15.0, now 22.5" in msg
    # no what-if at all: IDENTICAL is better than the baseline's DIVERGED
    assert _check_against(base, tmp_path) == (0, "PASS")


def test_baseline_judges_where_the_first_divergence_moved(tmp_path: Path) -> None:
    later = _baseline(tmp_path, lambda d: d.update(t_s=d["t_s"] + 5.0))  # now diverging 5 s earlier than then
    code, msg = _check_against(later, tmp_path, "--set", "pid.kp=0.6")
    assert code == 1 and "[worse:" in msg and "at t=5.000 s, now control.yaw_moment_nm at t=0.000 s" in msg
    other = _baseline(tmp_path, lambda d: d.update(signal="yaw_moment_other"))
    assert _check_against(other, tmp_path, "--set", "pid.kp=0.6")[0] == 1


def test_baseline_of_a_clean_run_fails_any_divergence(tmp_path: Path, capsys) -> None:
    base = tmp_path / "clean.json"
    assert main(["check", str(PAPER), "--json", str(base)]) == 0
    code, msg = _check_against(base, tmp_path, "--set", "pid.kp=0.6")
    assert code == 1 and "[worse: baseline PASS IDENTICAL, now FAIL DIVERGED]" in msg
    assert "not checked this time: case-2.mcap, case-3" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("text", "problem"),
    [("not json", "not valid JSON"), ('{"logs": []}', "not a baseline"), ('{"format": "uuvlab-check"}', "version")],
)
def test_bad_baseline_is_one_line(tmp_path: Path, capsys, text: str, problem: str) -> None:
    base = tmp_path / "b.json"
    base.write_text(text)
    assert main(["check", str(CASE1), "--baseline", str(base)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(base) in err and problem in err


# --- --resim: the closed-loop Table 6 within declared bounds -------------------------------------


def _resim_folder(tmp_path: Path, toml: str | None) -> Path:
    folder = tmp_path / "runs"
    folder.mkdir()
    shutil.copy2(CASE1, folder / CASE1.name)
    if toml is not None:
        (folder / "check.toml").write_text(toml)
    return folder


def test_resim_within_and_out_of_bounds(tmp_path: Path, capsys) -> None:
    folder = _resim_folder(tmp_path, "[resim]\nmax_std_deviation_deg = 2.0\nmax_abs_deviation_deg = 11.0\n")
    out = tmp_path / "r.json"
    assert main(["check", str(folder), "--resim", "--json", str(out)]) == 0
    (entry,) = json.loads(out.read_text())["logs"]
    # case-1's world is its recorded scenario: the closed-loop baseline is the recording itself, whose
    # Table 6 is datasets/README.md's (10.04, 1.03, 1.83)
    t6 = entry["resim"]["table6"]
    assert [round(t6[k], 2) for k in ("max_abs_deviation_deg", "mean_deviation_deg", "std_deviation_deg")] == [
        10.04,
        1.03,
        1.83,
    ]
    assert entry["resim"]["credibility"] == "EXACT" and entry["resim"]["failures"] == []
    assert "within bounds" in capsys.readouterr().out
    (folder / "check.toml").write_text(
        '[resim]\nmax_std_deviation_deg = 2.0\n\n[logs."case-1.bag"]\nreason = "tighter for this run"\n'
        "resim = { max_abs_deviation_deg = 10.0 }\n"
    )
    junit = tmp_path / "r.xml"
    assert main(["check", str(folder), "--resim", "--junit", str(junit)]) == 1
    (case,) = _suite(junit).findall("testcase")
    message = case.find("failure").get("message", "")
    assert "IDENTICAL; closed loop (scenario world, EXACT)" in message
    assert message.endswith("out of bounds: max |deviation| (deg) 10.041 > 10")  # the log's own bound replaces [resim]


def test_resim_what_if_is_the_simulated_what_if(tmp_path: Path) -> None:
    from uuvlab.campaign.plan import plan_campaign
    from uuvlab.logs.writers import write_log
    from uuvlab.metrics import score_run
    from uuvlab.sim.runner import simulate
    from uuvlab.sim.scenarios import get_scenario

    folder = _resim_folder(tmp_path, "[resim]\nmax_abs_deviation_deg = 11.0\n")
    out = tmp_path / "w.json"
    main(["check", str(folder), "--resim", "--set", "pid.kp=0.3", "--json", str(out)])
    (entry,) = json.loads(out.read_text())["logs"]
    assert entry["verdict"] == "DIVERGED" and entry["status"] == "FAIL"
    # independently: the dataset's scenario simulated with kp = 0.3, written, read back and scored
    config = open_log(CASE1).controller_config().with_overrides({"pid.kp": 0.3})
    path = tmp_path / "kp03.bag"
    write_log(simulate(get_scenario("paper-case-1"), config=config).records, path, "ros1")
    expected = score_run(open_log(path), settings=plan_campaign([str(CASE1)])[0].settings).figures
    for key in ("max_abs_deviation_deg", "mean_deviation_deg", "std_deviation_deg"):
        assert entry["resim"]["table6"][key] == pytest.approx(expected[key], abs=1e-9), key


def test_resim_without_bounds_says_so(tmp_path: Path, capsys) -> None:
    folder = _resim_folder(tmp_path, None)
    assert main(["check", str(folder), "--resim"]) == 0
    assert "no bounds declared" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("toml", "problem"),
    [
        ("[resim]\nmax_std_deg = 1.0\n", "[resim]: resim: thresholds.max_std_deg: unknown key"),
        ('[logs."case-1.bag"]\nreason = "x"\nresim = 3\n', "resim: expected a table of bounds"),
        ("[resim]\nmax_std_deviation_deg = -1\n", "must be a number >= 0"),
    ],
)
def test_bad_resim_bounds_are_one_line(tmp_path: Path, capsys, toml: str, problem: str) -> None:
    folder = _resim_folder(tmp_path, toml)
    assert main(["check", str(folder), "--resim"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "check.toml" in err and problem in err
