"""Evaluation windows on a hand-built series: which samples each rule keeps."""

from __future__ import annotations

import numpy as np
import pytest

from uuvlab.metrics import SettingsError, Window

T = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
E = np.array([12.0, 6.0, 1.5, -3.0, 0.5, 2.5])  # first within 2 deg at t = 2


def _kept(window: Window) -> tuple[list[float], float | None, float | None]:
    mask, start, end = window.mask(T, E)
    return T[mask].tolist(), start, end


def test_arrival_from_the_first_sample_in_the_band_to_the_end() -> None:
    # Leaving the band afterwards (-3, 2.5) does not end the window.
    assert _kept(Window()) == ([2.0, 3.0, 4.0, 5.0], 2.0, 5.0)
    # A 0.5 deg band: first |e| <= 0.5 at t = 4.
    assert _kept(Window.arrival(0.5)) == ([4.0, 5.0], 4.0, 5.0)
    # Never within 0.1 deg: an empty window, no times.
    assert _kept(Window.arrival(0.1)) == ([], None, None)


def test_whole_from_and_interval() -> None:
    assert _kept(Window.whole()) == (T.tolist(), 0.0, 5.0)
    assert _kept(Window.from_time(3.0)) == ([3.0, 4.0, 5.0], 3.0, 5.0)  # t >= start, inclusive
    assert _kept(Window.interval(1.0, 3.0)) == ([1.0, 2.0, 3.0], 1.0, 3.0)  # both ends inclusive
    assert _kept(Window.interval(1.2, 1.8)) == ([], None, None)
    assert _kept(Window.from_time(9.0)) == ([], None, None)


def test_parse_and_describe() -> None:
    assert Window.parse("arrival") == Window()
    assert Window.parse(" arrival:1.5 ") == Window.arrival(1.5)
    assert Window.parse("whole") == Window.whole()
    assert Window.parse("from:20") == Window.from_time(20)
    assert Window.parse("interval:21:22") == Window.interval(21, 22)
    assert Window().describe() == "from first arrival within 2 deg"
    assert Window.whole().describe() == "whole run"
    assert Window.from_time(20).describe() == "from t = 20 s"
    assert Window.interval(1.5, 3).describe() == "t = 1.5 .. 3 s"


@pytest.mark.parametrize("text", ["since:3", "from", "from:x", "interval:1", "whole:2", "arrival:1:2", "arrival:-1"])
def test_parse_errors(text: str) -> None:
    with pytest.raises(SettingsError, match="window"):
        Window.parse(text)


def test_impossible_windows() -> None:
    with pytest.raises(SettingsError, match="window.end_s"):
        Window.interval(5, 1)
    with pytest.raises(SettingsError, match="window.start_s"):
        Window("from")
    with pytest.raises(SettingsError, match="window.band_deg"):
        Window.arrival(0.0)
    with pytest.raises(SettingsError, match="unknown kind"):
        Window("after")


def test_from_dict_round_trip() -> None:
    w = Window.interval(2.0, 8.0)
    assert Window.from_dict(w.to_dict()) == w
    assert Window.from_dict({"kind": "from", "start_s": 20.0}) == Window.from_time(20.0)
    with pytest.raises(SettingsError, match="window.begin"):
        Window.from_dict({"kind": "from", "begin": 1.0})
    with pytest.raises(SettingsError, match="expected a table"):
        Window.from_dict(["whole"])
