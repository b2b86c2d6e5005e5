"""The fuzz target of issue 12: mutated logs of every format give a MissionLog or a LogError, nothing else.

Each target (one seed log per format, see ``fuzz.TARGETS``) is fuzzed in a bounded child
process (``RLIMIT_AS`` 2 GiB, a per-example alarm and watchdog) for ``fuzz.SUITE_EXAMPLES``
examples (derandomised with ``CI=true``: the same inputs on every machine, however busy), or
for its share of ``UUVLAB_FUZZ_SECONDS`` where that is set (a longer local exploration). A failure names the exception, the uuvlab frame it came from, the mutation
and the folder under pytest's tmp holding the input that reproduces it.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.logs.hostile import fuzz

pytestmark = pytest.mark.fuzz


@pytest.fixture(scope="session")
def fuzz_seeds(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One small log per seed format (a two-second simulation, tens of KB each)."""
    return fuzz.write_seeds(tmp_path_factory.mktemp("fuzz-seeds"))


def test_seeds_are_small_and_parse(fuzz_seeds: Path) -> None:
    """The seeds open cleanly and the structure-aware parsers find records (else the fuzz stops at the magic)."""
    from uuvlab.logs import open_log

    for target in fuzz.TARGETS.values():
        member = fuzz_seeds / target.member
        assert member.stat().st_size < 200_000, target
        assert open_log(fuzz_seeds / target.seed, cache=False).meta.message_count > 0, target
        if target.kind != "yaml":
            assert len(fuzz.PARSERS[target.kind](member.read_bytes()).fields) > 100, target


@pytest.mark.parametrize("name", list(fuzz.TARGETS))
def test_fuzz_only_log_errors(name: str, fuzz_seeds: Path, tmp_path: Path) -> None:
    """Every mutated input of target ``name`` opens, or fails with a LogError, in bounded time and memory."""
    seconds, examples = fuzz.budget()
    result = fuzz.run_target(name, fuzz_seeds, tmp_path / name, seconds, max_examples=examples)
    assert result.examples == examples if examples < 10**6 else result.examples > 0, result.summary()
    if result.failures:
        pytest.fail(result.summary(), pytrace=False)
