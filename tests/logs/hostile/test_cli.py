"""D12: every verb answers a hostile or loose command line with one stderr line and exit 2.

Each case runs ``uuvlab ARGV`` in a bounded child (``cli_bounded``: RLIMIT_AS 2 GiB,
a timeout). Exit 3 ("internal error, please report") is for genuine bugs only: it is
tested in-process with a handler made to raise, with and without ``--debug``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from uuvlab import cli
from uuvlab.replay.comparison import SIGNALS

from ..paths import HOSTILE
from .bounded import REPO, cli_bounded

CASE1 = REPO / "datasets" / "paper" / "case-1.bag"
DEEP_JSON = "[" * 5000 + "]" * 5000
DEEP_TOML = "x = " + "[" * 5000 + "]" * 5000 + "\n"


def one_line_exit_2(argv: list[str]) -> str:
    """Run ``uuvlab ARGV``; assert exit 2 and exactly one stderr line; that line."""
    done = cli_bounded(argv)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, (done.returncode, done.stderr[-3000:])
    assert "Traceback" not in done.stderr and "internal error" not in lines[0]
    return lines[0]


def _file(tmp_path: Path, name: str, data: bytes | str) -> str:
    p = tmp_path / name
    p.write_bytes(data if isinstance(data, bytes) else data.encode())
    return str(p)


@pytest.mark.parametrize(
    "name,data,says",
    [
        ("config.json", bytes(range(256)) * 8, "not UTF-8"),
        ("config.toml", b"\x00\xff\xfe binary \x80", "not UTF-8"),
        ("config.json", DEEP_JSON, "nested too deeply"),
        ("config.toml", DEEP_TOML, "nested too deeply"),
        ("config.json", "{not json", "not valid JSON"),
        ("config.json", '{"pid": {"kp": "abc"}}', "pid.kp"),
    ],
)
def test_replay_config_files(tmp_path: Path, name: str, data: bytes | str, says: str) -> None:
    line = one_line_exit_2(["replay", str(CASE1), "--config", _file(tmp_path, name, data)])
    assert line.startswith("uuvlab replay: error: --config") and says in line


def test_replay_json_into_a_missing_folder_or_onto_a_folder(tmp_path: Path) -> None:
    line = one_line_exit_2(["replay", str(CASE1), "--json", str(tmp_path / "no" / "such" / "r.json")])
    assert "does not exist" in line
    line = one_line_exit_2(["replay", str(CASE1), "--json", str(tmp_path)])
    assert "is a folder" in line


def test_an_unknown_tolerance_signal_is_refused_with_the_known_ones() -> None:
    line = one_line_exit_2(["replay", str(CASE1), "--tolerance", "nosuch.sig=1"])
    assert "unknown signal 'nosuch.sig'" in line
    assert all(f"{table}.{name}" in line for table, names in SIGNALS.items() for name in names)


def test_known_tolerance_names_are_taken() -> None:
    from uuvlab.cliargs import parse_tolerances

    table, names = next(iter(SIGNALS.items()))
    got = parse_tolerances(["1e-9", f"{table}.{names[0]}=1e-6", f"{names[-1]}=0.5"], SIGNALS)
    assert got == {"*": 1e-9, f"{table}.{names[0]}": 1e-6, names[-1]: 0.5}


def test_a_deep_set_value_is_one_line() -> None:
    line = one_line_exit_2(["replay", str(CASE1), "--set", "pid.kp=" + DEEP_JSON])
    assert "nested too deeply" in line


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["nosuch"],
        ["score"],
        ["replay"],
        ["replay", str(CASE1), "--order", "sideways"],
        ["simulate", "--duration", "abc"],
        ["inspect"],
        ["score", str(CASE1), "--workers", "many"],
        ["compare", "a"],
        ["demo", "--target", "north"],
    ],
)
def test_argparse_errors_are_one_line(argv: list[str]) -> None:
    line = one_line_exit_2(argv)
    assert ": error: " in line and "usage:" not in line and "--help" in line


def test_help_still_prints_the_usage() -> None:
    done = cli_bounded(["score", "--help"])
    assert done.returncode == 0 and "usage: uuvlab score" in done.stdout


def _broken_handler(args: argparse.Namespace) -> int:
    raise KeyError("a bug")


def test_an_unexpected_exception_is_one_line_and_exit_3(monkeypatch, capsys) -> None:
    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", _namespace_with(_broken_handler, debug=False))
    assert cli.main(["demo"]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["uuvlab demo: internal error, please report: KeyError: 'a bug'"]


def test_debug_adds_the_traceback(monkeypatch, capsys) -> None:
    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", _namespace_with(_broken_handler, debug=True))
    assert cli.main(["--debug", "demo"]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith("Traceback") and "_broken_handler" in "\n".join(err)
    assert err[-1] == "uuvlab demo: internal error, please report: KeyError: 'a bug'"


def _namespace_with(handler, *, debug: bool):
    def parse_args(self, args=None, namespace=None):
        return argparse.Namespace(verb="demo", handler=handler, debug=debug)

    return parse_args


def test_the_debug_flag_is_taken_before_and_after_the_verb() -> None:
    parser = cli.build_parser()
    assert parser.parse_args(["--debug", "demo"]).debug is True
    assert parser.parse_args(["demo", "--debug"]).debug is True
    assert parser.parse_args(["demo"]).debug is False


def test_a_uuvlab_error_is_one_line_exit_2(monkeypatch, capsys) -> None:
    from uuvlab.errors import UsageError

    def handler(args: argparse.Namespace) -> int:
        raise UsageError("first line\nsecond line")

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", _namespace_with(handler, debug=False))
    assert cli.main(["demo"]) == 2
    assert capsys.readouterr().err.strip().splitlines() == ["uuvlab demo: error: first line second line"]


REPRODUCERS = sorted(p for p in HOSTILE.iterdir() if p.name != "README.md")


@pytest.mark.parametrize("entry", REPRODUCERS, ids=lambda p: p.name)
def test_no_reproducer_reaches_the_internal_error_handler_through_replay(entry: Path) -> None:
    target = entry
    inside = list(entry.iterdir()) if entry.is_dir() and not (entry / "metadata.yaml").exists() else []
    if len(inside) == 1:
        target = inside[0]
    done = cli_bounded(["replay", str(target)])
    lines = done.stderr.strip().splitlines()
    assert "Traceback" not in done.stderr and len(lines) <= 1, done.stderr[-3000:]
    assert done.returncode in (0, 1, 2) and "internal error" not in done.stderr, done.stderr[-3000:]
