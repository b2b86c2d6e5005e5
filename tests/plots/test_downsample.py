"""Downsampling of the visible window: hand-made series with known extremes."""

from __future__ import annotations

import numpy as np
import pytest

from uuvlab.plots.downsample import lttb, minmax, visible, window


def test_window_is_inclusive_and_open_ended():
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    assert window(t, 0.5, 1.5).tolist() == [1, 2, 3]
    assert window(t, None, 0.5).tolist() == [0, 1]
    assert window(t, 1.5, None).tolist() == [3, 4]
    assert window(t, 3.0, 4.0).tolist() == []


def test_minmax_keeps_every_spike_and_the_ends():
    n = 100_000
    y = np.zeros(n)
    spikes = {12_345: 9.0, 54_321: -7.0, 99_000: 3.0}
    for i, v in spikes.items():
        y[i] = v
    idx = minmax(y, 500)
    assert idx.size <= 500
    assert idx[0] == 0 and idx[-1] == n - 1
    assert np.all(np.diff(idx) > 0)
    assert set(spikes) <= set(idx.tolist())


def test_minmax_never_picks_nan_over_a_value():
    y = np.array([np.nan, 1.0, np.nan, 5.0, np.nan, -2.0, np.nan, 0.0] * 1000)
    idx = minmax(y, 50)
    inner = idx[1:-1]
    assert not np.isnan(y[inner]).any()


def test_lttb_keeps_a_lone_peak_and_exact_budget():
    x = np.arange(10_000, dtype=float)
    y = np.zeros_like(x)
    y[4_321] = 50.0
    idx = lttb(x, y, 300)
    assert idx.size == 300 and idx[0] == 0 and idx[-1] == 9_999
    assert 4_321 in idx


def test_short_series_are_left_alone():
    y = np.arange(10.0)
    assert minmax(y, 100).tolist() == list(range(10))
    assert lttb(y, y, 100).tolist() == list(range(10))


def test_visible_cuts_then_downsamples():
    t = np.linspace(0.0, 3600.0, 72_001)  # one hour at 20 Hz
    y = np.sin(t)
    idx = visible(t, y, 100.0, 200.0, max_points=400)
    assert idx.size <= 400
    assert t[idx].min() >= 100.0 and t[idx].max() <= 200.0
    assert t[idx[0]] == 100.0 and t[idx[-1]] == 200.0
    small = visible(t, y, 100.0, 101.0, max_points=400)
    assert small.tolist() == list(range(2000, 2021))  # 1 s at 20 Hz: all 21 samples
    with pytest.raises(ValueError):
        visible(t, y, None, None, max_points=10, method="nope")
