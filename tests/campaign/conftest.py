"""Real logs for the campaign tests: simulated runs written by the log writers."""

from __future__ import annotations

from pathlib import Path

import pytest

from uuvlab.logs.writers import write_log
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario

#: (file name, scenario, format, duration s): the small campaign of these tests.
CAMPAIGN = (
    ("case1.bag", "paper-case-1", "ros1", 24.0),
    ("case2.mcap", "paper-case-2", "mcap", 24.0),
    ("case3", "paper-case-3", "ros2-mcap", 24.0),
    ("calm/pool-calm", "pool-calm", "ros2-sqlite3", 20.0),
)

CAMPAIGN_TOML = """\
name = "pool-week"
[thresholds]
max_std_deviation_deg = 3.0
[runs."case1.bag"]
case = "I"
target_deg = 15.0
expected = "pass"
[runs."case2.mcap"]
case = "II"
expected = "pass"
"""


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    # The log layer's cache goes to a private folder (inherited by subprocesses).
    monkeypatch.setenv("UUVLAB_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))


@pytest.fixture(scope="session")
def campaign_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A campaign folder: four real logs in four formats, one damaged file, a campaign.toml."""
    root = tmp_path_factory.mktemp("campaign")
    for name, scenario, fmt, duration in CAMPAIGN:
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        write_log(simulate(get_scenario(scenario), duration_s=duration).records, path, fmt)
    (root / "broken.bag").write_bytes(b"#ROSBAG V2.0\n" + b"\x00garbage" * 50)
    (root / "campaign.toml").write_text(CAMPAIGN_TOML)
    (root / ".hidden").mkdir()
    (root / ".hidden" / "ignored.bag").write_bytes(b"not looked at")
    return root


def figures_by_key(rows) -> dict[str, dict]:
    """run_key -> the row's figures (what two scoring paths must agree on)."""
    from uuvlab.metrics.score import FIGURE_NAMES

    return {r["run_key"]: {k: r[k] for k in FIGURE_NAMES + ("sha256", "status", "error")} for r in rows}
