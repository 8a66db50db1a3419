"""XY plots (View → Plots → New XY plot…): one channel against another, over what the time plots
show, with a dot at the cursor (replay) or the newest sample (live); a map of the trajectory has
the reference dashed beside it and equal scales."""

from __future__ import annotations

import numpy as np
import pytest

from tests.support.recordings import simulated_log

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")

from imuscope.app.gui.xy_plot import MAX_XY_POINTS  # noqa: E402


def _curve(item):
    x, y = item.getData()
    return np.asarray(x), np.asarray(y)


def test_the_map_of_a_replay_draws_the_plots_window_with_the_reference_and_a_dot_at_the_cursor(
    make_window, qtbot, tmp_path
):
    log = simulated_log(tmp_path / "figure8.csv", "figure8", 20.0, seed=4)
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([str(log)])
    dialog = window.xy.new_xy_plot()  # View → Plots → New XY plot…: the map is what it offers first
    assert dialog.chosen() == ("pos_m_x", "pos_m_y", True)
    dialog.accept()
    xy = window.xy.xy_plots[-1]
    assert xy.windowTitle() == "pos N against pos E" and xy.plot.getViewBox().state["aspectLocked"]
    window.plots.set_x_window(
        window.clock.start_s + 4.0, window.clock.start_s + 10.0
    )  # 1500 samples
    window.replay.seek(window.clock.start_s + 8.0)
    qtbot.waitUntil(
        lambda: xy.current_point is not None and "the cursor" in xy.span_label.text(), timeout=3000
    )
    qtbot.wait(250)
    time_s, columns = window.loaded.block.time_s, window.session.replay_columns
    start, stop = window.plots.x_window()
    inside = (time_s >= start) & (time_s <= stop)
    x, y = _curve(xy.curve)
    np.testing.assert_allclose(
        x, columns["pos_m_x"][inside]
    )  # ≤ MAX_XY_POINTS samples: every one drawn
    np.testing.assert_allclose(y, columns["pos_m_y"][inside])
    rx, ry = _curve(xy.companion_curve)  # the reference, dashed
    np.testing.assert_allclose(rx, columns["true_pos_m_x"][inside])
    np.testing.assert_allclose(ry, columns["true_pos_m_y"][inside])
    index = window.clock.index()
    assert xy.current_point == pytest.approx((columns["pos_m_x"][index], columns["pos_m_y"][index]))
    (x0, x1), (y0, y1) = xy.plot.viewRange()  # the whole stretch in view
    assert x0 <= x.min() and x.max() <= x1 and y0 <= y.min() and y.max() <= y1
    window.plots.set_x_window(
        window.clock.start_s, window.clock.stop_s
    )  # 5000 samples: thinned, the newest kept
    qtbot.waitUntil(
        lambda: (
            len(_curve(xy.curve)[0]) <= MAX_XY_POINTS
            and _curve(xy.curve)[0][-1] == columns["pos_m_x"][-1]
        ),
        timeout=3000,
    )
    (x0, x1), (y0, y1) = xy.plot.viewRange()
    assert (
        x0 <= np.nanmin(columns["pos_m_x"]) and np.nanmax(columns["pos_m_x"]) <= x1
    )  # re-ranged to hold it all
    assert y0 <= np.nanmin(columns["true_pos_m_y"]) and np.nanmax(columns["true_pos_m_y"]) <= y1
    window.plots.set_x_window(window.clock.start_s + 4.0, window.clock.start_s + 10.0)
    xy.whole_box.setChecked(True)  # the whole log, whatever the plots show
    qtbot.waitUntil(lambda: "whole log" in xy.span_label.text(), timeout=3000)
    assert _curve(xy.curve)[0][-1] == columns["pos_m_x"][-1] and len(_curve(xy.curve)[0]) > 1500
    xy.equal_box.setChecked(False)
    assert not xy.plot.getViewBox().state["aspectLocked"]
    assert window.settings.xy_plots == [
        {"x": "pos_m_x", "y": "pos_m_y", "equal": False, "whole": True}
    ]
    xy.whole_box.setChecked(False)
    window.replay.seek(window.clock.start_s + 9.0)  # the dot follows the cursor
    qtbot.waitUntil(
        lambda: (
            xy.current_point
            == pytest.approx(
                (columns["pos_m_x"][window.clock.index()], columns["pos_m_y"][window.clock.index()])
            )
        ),
        timeout=3000,
    )
    xy.close()
    qtbot.waitUntil(lambda: not window.xy.xy_plots, timeout=3000)
    assert not window.xy._xy_timer.isActive()  # nothing left to draw: no timer


def test_live_an_xy_plot_follows_the_newest_samples(make_window, qtbot):
    window = make_window(device_url="sim://?scenario=mixed&realtime=1&seed=2")
    qtbot.waitUntil(lambda: window.plot_buffer.count > 50, timeout=20000)
    dialog = window.xy.new_xy_plot()
    dialog.choose("pos_m_x", "vel_mps_x")
    assert not dialog.equal_box.isChecked()  # metres against metres per second: no equal scales
    dialog.choose("mag_gauss_x", "mag_gauss_y")
    assert dialog.equal_box.isChecked()
    dialog.accept()
    xy = window.xy.xy_plots[-1]
    assert xy.companion[2] == "raw"  # the raw compass, dashed beside the corrected one
    qtbot.waitUntil(lambda: len(_curve(xy.curve)[0]) > 50, timeout=5000)
    first = len(_curve(xy.curve)[0])
    qtbot.waitUntil(
        lambda: len(_curve(xy.curve)[0]) > first, timeout=5000
    )  # it grows with the stream
    x, _ = _curve(xy.curve)
    buffered = window.plot_buffer.column("mag_gauss_x")
    assert np.isin(x[np.isfinite(x)][-10:], buffered).all()  # the buffer's own samples
    assert "newest" in xy.span_label.text() and xy.current_point is not None


def test_open_xy_plots_are_remembered_travel_in_a_setup_and_a_closed_one_is_forgotten(
    make_window, qtbot, tmp_path
):
    window = make_window(start_live=False)
    window.xy.open_xy_plot("pos_m_x", "pos_m_y", True)
    window.xy.open_xy_plot("acc_g_x", "gyro_dps_z", False)
    assert (
        window.xy.open_xy_plot("pos_m_x", "pos_m_y") is window.xy.xy_plots[0]
    )  # one per pair: brought to the front
    with pytest.raises(ValueError, match="no channel"):
        window.xy.open_xy_plot("pos_m_x", "no_such_column")
    setup = tmp_path / "study.json"
    window.tuning.export_setup(str(setup))
    window.close()  # closing the main window keeps them

    again = make_window(start_live=False)
    assert [(w.x_column, w.y_column, w.equal) for w in again.xy.xy_plots] == [
        ("pos_m_x", "pos_m_y", True),
        ("acc_g_x", "gyro_dps_z", False),
    ]
    assert all(w.isVisible() for w in again.xy.xy_plots)
    again.xy.xy_plots[0].close()  # closing one by hand forgets it
    qtbot.waitUntil(lambda: len(again.xy.xy_plots) == 1, timeout=3000)
    assert again.settings.xy_plots == [
        {"x": "acc_g_x", "y": "gyro_dps_z", "equal": False, "whole": False}
    ]
    assert again.tuning.import_setup(str(setup))  # the setup's XY plots in place of the open ones
    assert [(w.x_column, w.y_column) for w in again.xy.xy_plots] == [
        ("pos_m_x", "pos_m_y"),
        ("acc_g_x", "gyro_dps_z"),
    ]


def test_the_markers_are_drawn_where_they_were_set(make_window, qtbot, tmp_path):
    from tests.support.recordings import marked_recording

    log = marked_recording(tmp_path / "walk.csv", "walk", 8.0, seed=2, presses=(500, 1500))
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([str(log)])
    window.replay.seek(7.0)
    window.markers.add_replay_marker(
        "here"
    )  # a third, added on the replay (markers 1 and 2: 2.0 and 6.0 s)
    xy = window.xy.open_xy_plot("pos_m_x", "pos_m_y", True, whole=True)
    qtbot.waitUntil(lambda: len(xy.marker_points) == 3, timeout=3000)
    time_s, columns = window.loaded.block.time_s, window.session.replay_columns
    expected = []
    for marker in window.markers._replay_markers:
        i = int(np.searchsorted(time_s, marker.time_s))
        expected.append((columns["pos_m_x"][i], columns["pos_m_y"][i], marker.label))
    assert xy.marker_points == expected and expected[-1][2] == "3 here"
    xy.whole_box.setChecked(False)
    window.plots.set_x_window(
        time_s[0], time_s[0] + 3.0
    )  # only marker 1 (sample 500, 2 s in) is in view
    qtbot.waitUntil(lambda: [p[2] for p in xy.marker_points] == ["1"], timeout=3000)


def test_live_the_recordings_markers_are_drawn_where_they_were_set(make_window, qtbot, tmp_path):
    window = make_window(device_url="sim://?scenario=walk&realtime=1&seed=2")
    window.recording.record_to(tmp_path / "live.csv")
    qtbot.waitUntil(lambda: window.live.recorder.samples_written > 500, timeout=20000)
    number = window.markers.add_marker()
    window.markers.set_live_marker_note(number, "step")
    xy = window.xy.open_xy_plot("pos_m_x", "pos_m_y")
    qtbot.waitUntil(lambda: [p[2] for p in xy.marker_points] == ["1 step"], timeout=5000)
    time_s = window.plot_buffer.time()
    i = int(np.searchsorted(time_s, window.markers._recording_marker_times[number]))
    assert xy.marker_points[0][:2] == (
        window.plot_buffer.column("pos_m_x")[i],
        window.plot_buffer.column("pos_m_y")[i],
    )
    window.recording.stop_recording()
