"""Plot decimation (Qt-free): fewer points, every peak kept, gaps kept, bins fixed in time."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyqtgraph")  # imuscope.app.gui imports Qt on package import

from imuscope.core.session.buffers import peak_decimate  # noqa: E402


def _brute_force(time_s, values, bin_s):
    """Per bin floor(t / bin_s): (min, max) of the finite values, by a plain loop."""
    out = []
    for key in sorted(set(np.floor(time_s / bin_s))):
        inside = values[np.floor(time_s / bin_s) == key]
        inside = inside[np.isfinite(inside)]
        out.append((inside.min(), inside.max()) if inside.size else (np.nan, np.nan))
    return np.array(out).reshape(-1)


def test_min_max_per_bin_matches_a_brute_force_loop():
    rng = np.random.default_rng(3)
    time_s = np.cumsum(rng.uniform(0.002, 0.006, 3000))
    values = rng.normal(size=3000)
    values[rng.random(3000) < 0.05] = np.nan  # compass dropouts
    values[1200:1300] = np.nan  # a gap longer than a bin
    x, (y,) = peak_decimate(time_s, [values], 0.05)
    np.testing.assert_array_equal(y, _brute_force(time_s, values, 0.05))
    assert len(x) == len(y) < len(values) / 5
    assert np.nanmax(y) == np.nanmax(values) and np.nanmin(y) == np.nanmin(values)  # no peak lost


def test_bins_stay_put_while_the_window_scrolls():
    """The same samples give the same points whichever window they are seen in (no shimmer)."""
    time_s = np.arange(5000) * 0.004
    values = np.sin(time_s * 7.0) + 0.1 * np.cos(time_s * 91.0)
    x1, (y1,) = peak_decimate(time_s[100:3000], [values[100:3000]], 0.04)
    x2, (y2,) = peak_decimate(time_s[37:3000], [values[37:3000]], 0.04)
    common = x1 >= x1[2]  # past the first, partly filled bin
    np.testing.assert_array_equal(x1[common], x2[x2 >= x1[2]])
    np.testing.assert_array_equal(y1[common], y2[x2 >= x1[2]])


def test_sparse_data_is_left_alone():
    time_s = np.arange(50) * 0.1
    values = np.arange(50.0)
    x, (y,) = peak_decimate(time_s, [values], 0.1)
    np.testing.assert_array_equal(x, time_s)
    np.testing.assert_array_equal(y, values)


def test_a_silence_becomes_a_gap_in_the_plot_buffer():
    from imuscope.core.session.buffers import RollingColumns

    buffer = RollingColumns(100, ("acc_g_x",))
    buffer.append(
        {"time_s": np.array([0.0, 0.004, 0.008]), "acc_g_x": np.ones(3)}, break_gaps_s=0.25
    )
    buffer.append({"time_s": np.array([2.0, 2.004]), "acc_g_x": np.full(2, 2.0)}, break_gaps_s=0.25)
    values = buffer.column("acc_g_x")
    assert np.isnan(values[3]) and buffer.time()[3] == pytest.approx(
        1.004
    )  # the break sits mid-silence
    times, (decimated,) = peak_decimate(buffer.time(), [values], bin_s=0.1, max_points_per_bin=1)
    assert np.isnan(decimated).any()  # and survives decimation to a pixel per 0.1 s
    np.testing.assert_array_equal(values[[0, 1, 2, 4, 5]], [1, 1, 1, 2, 2])
    assert np.all(np.diff(buffer.time()) > 0)
    buffer.append({"time_s": np.array([2.008]), "acc_g_x": np.array([3.0])}, break_gaps_s=0.25)
    assert buffer.count == 7  # no break without a silence
