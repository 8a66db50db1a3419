"""Errors against a ground truth (imuscope.core.analysis.truth) and the replay's reference views."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from imuscope.core.frames import quat_from_axis_angle, quat_multiply, quat_normalize
from imuscope.core.analysis.truth import (
    aligned_reference_position,
    attitude_errors_deg,
    rmse,
    truth_scores,
)


def _reference(n=50, seed=1):
    return quat_normalize(np.random.default_rng(seed).normal(size=(n, 4)))


@pytest.mark.parametrize(
    "axis, heading, inclination",
    [((0, 0, 1), 10.0, 0.0), ((1, 0, 0), 0.0, 10.0), ((0, 1, 0), 0.0, 10.0)],
)
def test_a_global_rotation_of_the_estimate_is_a_heading_or_an_inclination_error(
    axis, heading, inclination
):
    q_ref = _reference()
    turn = np.tile(quat_from_axis_angle(np.array(axis, float), np.deg2rad(10.0)), (len(q_ref), 1))
    errors = attitude_errors_deg(
        quat_multiply(turn, q_ref), q_ref
    )  # turned in the world (ENU) frame
    np.testing.assert_allclose(errors["total"], 10.0, atol=1e-6)
    np.testing.assert_allclose(
        errors["heading"], heading, atol=1e-4
    )  # arccos near 0: ~1e-6° of rounding
    np.testing.assert_allclose(errors["inclination"], inclination, atol=1e-4)
    # the sign of a quaternion is no error
    assert np.nanmax(attitude_errors_deg(-q_ref, q_ref)["total"]) < 1e-5


def test_an_unknown_reference_gives_no_error_and_the_rmse_skips_it():
    q_ref = _reference()
    q_ref[5:10] = np.nan
    errors = attitude_errors_deg(q_ref, q_ref)
    assert np.isnan(errors["total"][5:10]).all() and np.nanmax(errors["total"]) < 1e-5
    assert rmse(np.array([3.0, np.nan, 4.0])) == pytest.approx(np.sqrt(12.5))
    assert rmse(np.array([3.0, 100.0, 4.0]), where=np.array([True, False, True])) == pytest.approx(
        np.sqrt(12.5)
    )
    assert np.isnan(rmse(np.array([np.nan])))


def test_the_reference_position_starts_where_the_estimate_starts():
    t = np.linspace(0, 1, 11)[:, None]
    estimate = np.hstack([t, 2 * t, 0 * t])
    reference = estimate + np.array([100.0, -50.0, 7.0])  # motion capture's own origin
    reference[0] = np.nan  # hidden markers at the start
    aligned = aligned_reference_position(reference, estimate)
    np.testing.assert_allclose(aligned[1:], estimate[1:], atol=1e-12)
    assert np.isnan(aligned[0]).all()
    scores = truth_scores(
        _reference(11), _reference(11), estimate + [0.0, 0.0, 0.1 * 10], reference
    )
    assert scores["total_rmse_deg"] == pytest.approx(0.0, abs=1e-5)
    assert scores["position_final_m"] == pytest.approx(
        0.0, abs=1e-12
    )  # a constant offset aligns away


# --- in the window -----------------------------------------------------------------------------
@pytest.mark.gui
def test_a_log_with_a_ground_truth_shows_its_errors_and_reference_trajectory(
    make_window, qtbot, sim_log, tmp_path
):
    pytest.importorskip("pyqtgraph.opengl")
    from imuscope.core.logs import CsvV1Writer, open_log

    window = make_window(start_live=False)
    assert "truth" not in window.plots.shown_keys  # nothing to compare with yet
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([sim_log])
    block, results = window.loaded.block, window.loaded.results
    assert block.has_truth and "truth" in window.plots.shown_keys
    # the error plot takes the whole row above the flag lanes, its time axis lined up with theirs
    qtbot.wait(100)
    boxes = {
        key: window.plots.plots[key].getViewBox().sceneBoundingRect() for key in ("truth", "flags")
    }
    assert boxes["truth"].left() == pytest.approx(boxes["flags"].left(), abs=1.0)
    assert boxes["truth"].width() == pytest.approx(boxes["flags"].width(), abs=1.0)
    window.replay.seek(window.clock.start_s + 7.0)
    index = window.clock.index()
    expected = attitude_errors_deg(
        results.quat[index : index + 1], block.true_quat[index : index + 1]
    )
    readout = window.plots.readouts["truth"].toPlainText()
    total = float(readout.split("total")[1].split()[0])
    span = np.subtract(*window.plots.plots["truth"].viewRange()[1][::-1])
    assert total == pytest.approx(
        float(expected["total"][0]), abs=10 ** -(3 - np.floor(np.log10(span)))
    )
    every = attitude_errors_deg(results.quat, block.true_quat)
    for name in ("total", "heading", "inclination"):
        np.testing.assert_allclose(window.session.replay_columns[f"err_{name}_deg"], every[name])
    # tilt comes from gravity and is good; heading is off by the simulated unit's uncalibrated
    # hard and soft iron (this log has no compass calibration), which is what the plot is for
    assert np.nanmax(every["inclination"]) < 2.0 < np.nanmean(every["heading"])
    # a selected range reads the errors' RMSE over it, as BROAD scores a trial
    from imuscope.core.session.range_stats import significant

    window.range.select_range(window.clock.start_s + 2.0, window.clock.start_s + 9.0)
    inside = (block.time_s >= window.clock.start_s + 2.0) & (
        block.time_s <= window.clock.start_s + 9.0
    )
    table = window.range.range_panel.table
    row = next(
        r
        for r in range(table.rowCount())
        if table.item(r, 0).text().startswith("Error vs ref.")
        and table.item(r, 1).text() == "heading"
    )
    assert table.item(row, 4).text() == significant(rmse(every["heading"][inside]))
    # the reference position is drawn dashed in the position plot, aligned to the estimate's start
    curves = window.plots.items["pos"].columns
    assert len(curves) == 6 and np.isfinite(curves[3]).any()
    # and can be the 3D view's second trajectory
    index = window.compare_choice.findData("@reference")
    assert index > 0
    window.compare_choice.setCurrentIndex(index)
    window.compare_choice.activated.emit(index)
    assert window.scene.trail_compare.visible()
    reference = aligned_reference_position(block.true_pos_m, results.pos_m)
    shown = np.asarray(window.scene.trail_compare.pos)
    from imuscope.core.frames import enu_to_gl

    known = reference[np.all(np.isfinite(reference), axis=1)]
    step = int(np.ceil(len(known) / len(shown)))  # the trail is thinned to its point budget
    np.testing.assert_allclose(shown, enu_to_gl(known[::step]), atol=1e-6)
    # Reset position moves the second trajectory with the first
    window.replay.seek(window.clock.start_s + 6.0)
    origin = results.pos_m[window.clock.index()]
    window.reset_position_action.trigger()
    np.testing.assert_allclose(
        np.asarray(window.scene.trail_compare.pos), enu_to_gl(known[::step] - origin), atol=1e-5
    )

    # a log without a truth: no error plot, no reference to compare with
    plain = tmp_path / "no-truth.csv"
    with CsvV1Writer(
        plain, {"device": "PhidgetSpatial 3/3/3 1056", "data_interval_ms": 4}
    ) as writer:
        writer.write(
            dataclasses.replace(
                open_log(sim_log).read_all(), true_quat=None, true_pos_m=None, moving=None
            )
        )
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([plain])
    assert not window.loaded.block.has_truth
    assert "truth" not in window.plots.shown_keys and "truth" in window.plots.wanted_keys
    assert window.compare_choice.findData("@reference") < 0
    assert not window.scene.trail_compare.visible()


@pytest.mark.gui
def test_live_on_the_simulator_the_errors_against_its_truth_are_plotted(
    make_window, qtbot, sim_log
):
    pytest.importorskip("pyqtgraph.opengl")
    window = make_window(device_url="sim://?scenario=figure8&realtime=1&seed=3")
    assert window.live.has_truth and "truth" in window.plots.shown_keys
    qtbot.waitUntil(lambda: window.plot_buffer.count > 500, timeout=20000)
    inclination = window.plot_buffer.column("err_inclination_deg")
    # the session's worker computes the truth's errors from when a plot asks for them: the rows
    # from before that (its first few blocks) may have none
    assert (
        np.isfinite(inclination[-250:]).all() and np.nanmax(inclination[-250:]) < 5.0
    )  # tilt from gravity: good
    reference = np.column_stack([window.plot_buffer.column(f"true_pos_m_{a}") for a in "xyz"])
    estimate = np.column_stack([window.plot_buffer.column(f"pos_m_{a}") for a in "xyz"])
    assert np.isfinite(reference[-250:]).all()
    first = np.flatnonzero(np.isfinite(estimate).all(axis=1) & np.isfinite(reference).all(axis=1))[
        0
    ]
    np.testing.assert_allclose(
        reference[first], estimate[first], atol=1e-9
    )  # aligned where the estimate starts
    qtbot.waitUntil(
        lambda: window.plots.readouts["truth"].toPlainText().startswith("total"), timeout=5000
    )

    # behind the USB driver (packets, decoder, device clock) the truth still lines up
    window.connect_device("sim://?scenario=figure8&realtime=1&seed=3&usb=1")
    qtbot.waitUntil(
        lambda: window.live is not None and window.plot_buffer.count > 500, timeout=20000
    )
    assert (
        window.live.has_truth
        and np.nanmax(window.plot_buffer.column("err_inclination_deg")[-250:]) < 5.0
    )

    # a replayed log streamed as a device carries no truth live: no error plot
    from imuscope.core.devices.replay import replay_url_for

    window.connect_device(replay_url_for(sim_log, speed=1.0))
    qtbot.waitUntil(
        lambda: window.live is not None and window.plot_buffer.count > 50, timeout=20000
    )
    assert not window.live.has_truth and "truth" not in window.plots.shown_keys
    assert np.isnan(window.plot_buffer.column("err_total_deg")).all()
