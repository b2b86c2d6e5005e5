"""The committed sample datasets as data: which scenario, where, in which format.

``DATASETS`` is what ``make datasets`` writes under ``datasets/``; the rest
says how each folder is judged and what the compass-rate study runs.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Dataset:
    """One committed log: where, which scenario, which format."""

    folder: str
    filename: str
    scenario: str
    fmt: str
    compression: str | None = None
    duration_s: float | None = None
    case: str | None = None
    expected: str = "pass"


DATASETS: tuple[Dataset, ...] = (
    Dataset("paper", "case-1.bag", "paper-case-1", "ros1", "bz2", case="I"),
    Dataset("paper", "case-2.mcap", "paper-case-2", "mcap", "zstd", case="II"),
    Dataset("paper", "case-3", "paper-case-3", "ros2-mcap", "zstd", case="III"),
    Dataset("pool-campaign", "01-case1-left.bag", "pool-case-1", "ros1", "bz2", 60.0, case="I"),
    Dataset("pool-campaign", "02-case2-right", "pool-case-2", "ros2-mcap", "zstd", 60.0, case="II"),
    Dataset("pool-campaign", "03-case3-axis.mcap", "pool-case-3", "mcap", "zstd", 60.0, case="III"),
    Dataset(
        "pool-campaign", "04-compass-10hz.mcap", "pool-compass-10hz", "mcap", "zstd", 60.0, case="II", expected="fail"
    ),
    Dataset("pool-campaign", "05-calm.bag", "pool-calm", "ros1", "bz2", 60.0),
    Dataset("pool-campaign", "06-cross-current.bag", "pool-cross-current", "ros1", "bz2", 60.0),
    Dataset("pool-campaign", "07-dropout-burst", "pool-dropout-burst", "ros2-sqlite3", "zstd-message", 50.0),
    Dataset("pool-campaign", "08-dead-probe.mcap", "pool-dead-probe", "mcap", "zstd", 60.0),
    Dataset("pool-campaign", "09-compass-bias", "pool-compass-bias", "ros2-mcap", "zstd", 60.0),
    Dataset("pool-campaign", "10-uncompensated-temperature.bag", "pool-uncompensated-temperature", "ros1", "bz2", 60.0),
    Dataset("pool-campaign", "11-paper-rule", "pool-paper-rule", "ros2-sqlite3", "zstd-message", 60.0),
    Dataset("pool-campaign", "12-recorder-jitter", "pool-recorder-jitter", "ros2-mcap", "zstd", 60.0),
    Dataset("pool-campaign", "13-bend.mcap", "tunnel-bend", "mcap", "zstd", 90.0),
)

#: campaign.toml of each folder (``uuvlab score``): the evaluation window, None for the default.
#: The pool campaign is judged from 20 s on, as the paper reads its pool runs.
CAMPAIGN_WINDOW_FROM_S: dict[str, float | None] = {"paper": None, "pool-campaign": 20.0}

#: The compass-rate study: scenario and the rates it is run at (and one output_scale run).
RATE_STUDY = (("pool-calm", (10.0, 20.0, 50.0)), ("pool-case-2", (10.0, 20.0, 50.0)))
RATE_STUDY_SCALES = (0.5, 0.75)

#: The paper's own reading of its pool runs: "stable near the target heading after about 20 s".
FROM_S = 20.0
