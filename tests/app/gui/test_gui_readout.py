"""The plots' value readouts: the numbers at the time cursor (replay) or of the newest sample
(live), in each plot's corner, checked against the log's own samples and results."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

pytest.importorskip("pyqtgraph")
from imuscope.core.session.plot_table import PLOTS, Channel, PlotSpec  # noqa: E402
from imuscope.app.gui.readout import (
    FLAGS_NONE,
    NO_VALUE,
    decimals_for_span,
    readout_html,  # noqa: E402
    value_text,
)

SPECS = {spec.key: spec for spec in PLOTS}


def _plain(html: str) -> str:
    return re.sub(r"<[^>]+>", "", html).replace("&nbsp;", " ")


def _values(window, key: str) -> dict[str, str]:
    """label → the text the readout of plot ``key`` shows for it."""
    text = window.plots.readouts[key].toPlainText()
    labels = [c.label for c in SPECS[key].channels if not c.dashed]
    pattern = "|".join(re.escape(label) for label in sorted(labels, key=len, reverse=True))
    return {m.group(1): m.group(2) for m in re.finditer(rf"({pattern})\s+(\S+)", text)}


def _span(window, key: str) -> float:
    low, high = window.plots.plots[key].viewRange()[1]
    return high - low


# --- formatting --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "span, decimals",
    [
        (4.0, 3),
        (1.0, 3),
        (400.0, 1),
        (0.015, 5),
        (9.99, 3),
        (10.0, 2),
        (2e6, 0),
        (1e-9, 6),
        (0.0, 3),
        (math.nan, 3),
    ],
)
def test_a_readout_has_about_four_significant_digits_of_the_plots_span(span, decimals):
    assert decimals_for_span(span) == decimals


def test_a_missing_value_reads_as_a_dash_and_a_rounded_zero_has_no_sign():
    assert value_text(math.nan, 3) == NO_VALUE
    assert value_text(math.inf, 3) == NO_VALUE
    assert value_text(-0.0001, 3) == "0.000"
    assert value_text(-0.0016, 3) == "-0.002"
    assert value_text(37.66, 1) == "37.7"


def test_the_readout_leaves_out_dashed_channels_and_marks_clipped_values():
    spec = PlotSpec(
        "t",
        "Test",
        "",
        (
            Channel("a", "a", "#fff"),
            Channel("raw", "raw", "#fff", dashed=True),
            Channel("b", "b", "#fff"),
        ),
        ceiling=3.0,
    )
    values = {"a": 0.5, "raw": 9.0, "b": 3.0}
    assert _plain(readout_html(spec, values.__getitem__, 3.2)) == "a 0.500  b ≥ 3.000"


def test_the_flag_readout_names_the_flags_that_are_set():
    spec = SPECS["flags"]
    states = {channel.column: 0.0 for channel in spec.channels}
    assert _plain(readout_html(spec, states.__getitem__, 5.0)) == FLAGS_NONE
    states["flag_stationary"] = states["flag_mag_dropout"] = 1.0
    assert _plain(readout_html(spec, states.__getitem__, 5.0)) == "stationary · compass dropout"
    silent = {channel.column: math.nan for channel in spec.channels}
    assert _plain(readout_html(spec, silent.__getitem__, 5.0)) == NO_VALUE


# --- in the window -----------------------------------------------------------------------------
def _expected(window, key: str, value: float) -> str:
    return value_text(value, decimals_for_span(_span(window, key)))


@pytest.mark.gui
def test_on_a_replay_each_plot_reads_out_the_samples_and_results_at_the_cursor(
    replay, qtbot, sim_log
):
    window = replay(sim_log)
    block, results = window.loaded.block, window.loaded.results

    def check_at_cursor():
        index = window.clock.index()
        acc = _values(window, "acc")
        for axis, label in enumerate("xyz"):
            assert acc[label] == _expected(window, "acc", block.acc_g[index, axis])
        gyro = _values(window, "gyro")
        assert gyro["z"] == _expected(window, "gyro", block.gyro_dps[index, 2])
        quat = _values(window, "quat")
        for axis, label in enumerate("wxyz"):
            assert quat[label] == _expected(window, "quat", results.quat[index, axis])
        pos = _values(window, "pos")
        for axis, label in enumerate("ENU"):
            assert pos[label] == _expected(window, "pos", results.pos_m[index, axis])
        return index

    window.replay.seek(window.clock.start_s + 6.0)
    first = check_at_cursor()

    # dragging the cursor in a plot, as a user does, moves the readouts with it
    window.plots.cursors[0].setValue(window.clock.start_s + 9.0)
    second = check_at_cursor()
    assert second > first
    assert window.plots.cursor_time_s == pytest.approx(window.clock.position_s)

    # View → Values in the plots: off hides every readout (and is remembered), on shows the current ones
    window.values_action.trigger()
    assert not any(readout.isVisible() for readout in window.plots.readouts.values())
    assert window.settings.show_values is False
    window.replay.seek(window.clock.start_s + 3.0)
    window.values_action.trigger()
    assert all(readout.isVisible() for readout in window.plots.readouts.values())
    check_at_cursor()


@pytest.mark.gui
def test_the_flag_readout_follows_the_stationary_detector_on_a_walk(
    replay, write_sim_log, tmp_path
):
    window = replay(write_sim_log(tmp_path / "walk.csv", "walk", 12.0, seed=3))
    results = window.loaded.results
    stationary = np.asarray(results.stationary, dtype=bool)
    assert stationary.any() and not stationary.all()
    flags = window.plots.readouts["flags"]
    for index in (
        int(np.flatnonzero(stationary)[len(np.flatnonzero(stationary)) // 2]),
        int(np.flatnonzero(~stationary)[len(np.flatnonzero(~stationary)) // 2]),
    ):
        window.replay.seek(float(results.time_s[index]))
        assert window.clock.index() == index
        assert ("stationary" in flags.toPlainText()) == bool(stationary[index])


@pytest.mark.gui
def test_live_the_readouts_show_the_newest_sample(make_window, qtbot):
    window = make_window(device_url="sim://?scenario=walk&realtime=1&seed=5")
    qtbot.waitUntil(lambda: np.linalg.norm(window.live_view.last["pos"]) > 1.0, timeout=30000)

    def east_m() -> float:
        text = _values(window, "pos").get("E", NO_VALUE)
        return float(text) if text != NO_VALUE else math.nan

    qtbot.waitUntil(lambda: east_m() == east_m(), timeout=5000)  # a number is shown
    walked = east_m()
    # shown at most a few frames ago: the newest sample that reads as shown is under 0.6 s old.
    # (In time, not metres: a foot-mounted walk's swing runs at 4 m/s, its stance at 0.)
    times, east = window.plot_buffer.time(), window.plot_buffer.column("pos_m_x")
    shown = np.flatnonzero(np.abs(east - walked) <= 0.01)  # the readout has 0.01 m steps here
    assert shown.size and times[-1] - times[shown[-1]] < 0.6
    qtbot.waitUntil(lambda: abs(east_m() - walked) > 0.2, timeout=10000)  # and it keeps up
    acc_z = float(_values(window, "acc")["z"])
    assert -6.0 < acc_z < 6.0  # a reading of the accelerometer's ±5 g range, in g
