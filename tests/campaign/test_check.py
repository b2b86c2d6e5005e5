"""``uuvlab check``: the golden-log regression gate, on the real datasets."""

from __future__ import annotations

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
