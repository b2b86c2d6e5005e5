"""Thresholds and ScoreSettings: validation, the failure sentences, the settings hash."""

from __future__ import annotations

import math

import pytest

from uuvlab.metrics import ScoreSettings, SettingsError, Thresholds, Window


def _figures(**values: object) -> dict[str, object]:
    base: dict[str, object] = {
        "window_samples": 10,
        "std_deviation_deg": 1.0,
        "max_abs_deviation_deg": 2.0,
        "mean_deviation_deg": -0.5,
        "settling_time_s": 4.0,
        "lateral_max_abs_m": 0.2,
        "within_5deg_share": 0.9,
    }
    base.update(values)
    return base


def test_default_is_the_papers_std_limit() -> None:
    t = Thresholds()
    assert t.failures(_figures()) == []
    assert t.failures(_figures(std_deviation_deg=3.0)) == []  # the limit itself passes
    assert t.failures(_figures(std_deviation_deg=3.5)) == ["std deviation (deg) 3.500 > 3"]
    assert t.failures(_figures(std_deviation_deg=None)) == ["std deviation (deg) none > 3"]
    assert t.failures(_figures(std_deviation_deg=math.nan)) == ["std deviation (deg) nan > 3"]
    assert t.failures(_figures(window_samples=0)) == [
        "evaluation window is empty: the heading never came within the band of the target "
        "(--window whole scores every reading)"
    ]


def test_every_check() -> None:
    t = Thresholds(
        max_std_deviation_deg=None,
        max_abs_deviation_deg=1.5,
        max_abs_mean_deviation_deg=0.25,
        max_settling_time_s=3,
        min_within_5deg_share=0.95,
        max_lateral_abs_m=0.1,
    )
    # |mean| = 0.5 > 0.25: the sign of the mean does not matter.
    assert t.failures(_figures()) == [
        "max |deviation| (deg) 2.000 > 1.5",
        "|mean deviation| (deg) 0.500 > 0.25",
        "settling time (s) 4.000 > 3",
        "max |lateral offset| (m) 0.200 > 0.1",
        "share within 5 deg 0.900 < 0.95",
    ]
    assert t.max_settling_time_s == 3.0 and isinstance(t.max_settling_time_s, float)


def test_from_dict_and_validation() -> None:
    assert Thresholds.from_dict({"max_std_deviation_deg": 2}) == Thresholds(max_std_deviation_deg=2.0)
    assert Thresholds.from_dict({}).to_dict()["max_std_deviation_deg"] == 3.0
    with pytest.raises(SettingsError, match="thresholds.max_std: unknown key"):
        Thresholds.from_dict({"max_std": 3})
    with pytest.raises(SettingsError, match="expected a table"):
        Thresholds.from_dict([3])
    # What a TOML file can hold that is no limit: a negative, an infinity, a bool, a string.
    for bad in (-1, math.inf, True, "3"):
        with pytest.raises(SettingsError, match="thresholds.max_std_deviation_deg"):
            Thresholds(max_std_deviation_deg=bad)


def test_config_hash_keys_on_every_setting() -> None:
    base = ScoreSettings().config_hash()
    assert len(base) == 16 and all(c in "0123456789abcdef" for c in base)
    # Equal settings hash equally (20 == 20.0); any change changes the hash.
    assert (
        ScoreSettings(window=Window.from_time(20)).config_hash()
        == ScoreSettings(window=Window.from_time(20.0)).config_hash()
    )
    changed = [
        ScoreSettings(window=Window.from_time(20)),
        ScoreSettings(thresholds=Thresholds(max_std_deviation_deg=2.0)),
        ScoreSettings(settle_band_deg=4.0),
        ScoreSettings(lateral_band_m=0.2),
        ScoreSettings(gap_factor=5.0),
        ScoreSettings(replay=True),
        ScoreSettings(replay=True, replay_overrides=(("pid.kp", 0.6),)),
    ]
    hashes = {s.config_hash() for s in changed}
    assert len(hashes) == len(changed) and base not in hashes
    assert ScoreSettings(replay_overrides=(("pid.kp", 0.6),)).to_dict()["replay_overrides"] == [["pid.kp", 0.6]]
