"""A replay shows what it holds (issue 18 §4): the whole path with the board where the cursor
is, one clock for the transport and the plots, a slider track that jumps where it is clicked,
the calibration the log header holds in the status line, and Disconnect as an action."""

import os

import numpy as np
import pytest

pytest.importorskip("pytestqt")
os.environ.setdefault("QT_QPA_PLATFORM", "xcb")

SCREENSHOTS = os.environ.get(
    "IMUSCOPE_TEST_SCREENSHOTS"
)  # a folder: the tests save what they show there


def _shot(window, name):
    if SCREENSHOTS:
        window.grab_image().save(os.path.join(SCREENSHOTS, name))


@pytest.fixture(scope="module")
def walk_log(tmp_path_factory):
    from tests.support.recordings import simulated_log

    return simulated_log(
        tmp_path_factory.mktemp("walk") / "walk.csv", "walk", 40.0, seed=3, serial="SIM-1056"
    )


def test_a_replay_draws_its_whole_path_with_the_board_at_the_cursor_and_the_tail_is_a_choice(
    replay, walk_log, qtbot
):
    window = replay(walk_log)
    clock, scene = window.clock, window.scene
    window.replay.seek(
        clock.stop_s
    )  # at the end, where the 10 s tail used to leave only the last stretch
    drawn = np.asarray(scene.trail.pos)
    whole = np.asarray(window.session.replay_pos)
    assert scene.trail.visible() and len(drawn) > 1000  # all 40 s, thinned to at most 4000 points
    from imuscope.core.frames import gl_to_enu

    np.testing.assert_allclose(
        gl_to_enu(drawn[0]), whole[0], atol=1e-5
    )  # from where the log starts …
    np.testing.assert_allclose(gl_to_enu(drawn[-1]), whole[-1], atol=1e-5)  # … to where it ends
    window.fit_trajectory()  # frames the path (not an empty grid)
    _shot(window, "replay-whole-path.png")

    window.replay.seek(clock.start_s + 10.0)  # halfway: the path ahead is still drawn, fainter
    alpha = np.asarray(scene.trail.color)[:, 3]
    assert (
        alpha.max() > 0.9
        and 0.0 < alpha.min() < 0.5
        and len(np.asarray(scene.trail.pos)) == len(drawn)
    )

    window.replay_tail_action.trigger()  # View → Fading tail on a replay: the live view's tail
    window.replay.seek(clock.stop_s)
    tail = np.asarray(scene.trail.pos)
    assert window.settings.replay_tail and len(tail) < 0.5 * len(drawn)
    window.replay_tail_action.trigger()
    assert not window.settings.replay_tail


def test_the_transport_and_the_plots_read_the_same_clock(replay, walk_log):
    window = replay(walk_log)
    start = window.clock.start_s
    window.replay.seek(start + 18.6)
    shown = float(window.transport.time_label.text().split(" s")[0])
    assert shown == pytest.approx(start + 18.6, abs=0.005)
    assert window.plots.cursors[0].value() == pytest.approx(shown, abs=0.005)


def test_a_click_on_the_slider_track_jumps_there(replay, walk_log, qtbot):
    from pyqtgraph.Qt import QtCore

    window = replay(walk_log)
    clock, slider = window.clock, window.transport.slider
    before = clock.position_s
    point = QtCore.QPoint(int(0.75 * slider.width()), slider.height() // 2)
    qtbot.mouseClick(slider, QtCore.Qt.MouseButton.LeftButton, pos=point)
    wanted = clock.start_s + 0.75 * (clock.stop_s - clock.start_s)
    assert clock.position_s - before > 20.0  # not a page step of a few milliseconds
    assert clock.position_s == pytest.approx(wanted, abs=0.05 * (clock.stop_s - clock.start_s))


def test_the_status_line_says_the_calibration_the_log_header_holds(replay, write_sim_log, tmp_path):
    import json

    host = {"gyro_offsets_dps": [0.12, -0.31, 0.05], "compass_correction_phidget13": None}
    path = write_sim_log(
        tmp_path / "corrected.csv", "figure8", 6.0, 2, calibration=json.dumps({"host": host})
    )
    window = replay(path)
    window._update_status()
    assert "calibration: gyro offsets corrected while recording" in window.counters_label.text()
    assert "none in the log" not in window.counters_label.text()

    plain = write_sim_log(tmp_path / "plain.csv", "figure8", 6.0, 2)
    other = replay(plain)
    other._update_status()
    assert "calibration: none in the log" in other.counters_label.text()


def test_disconnect_is_an_action_not_a_checkbox(make_window, qtbot):
    window = make_window(device_url="sim://?scenario=rest&realtime=1")
    qtbot.waitUntil(lambda: window.mode == "live", timeout=20000)
    action = window.connect_action
    device_menu = next(a.menu() for a in window.menuBar().actions() if a.text() == "&Device")
    assert (
        action in device_menu.actions()
        and not action.isCheckable()
        and action.text() == "Disconnect"
    )
    _shot(window, "device-menu-disconnect.png")
    action.trigger()
    assert (
        window.mode == "idle"
        and window.live is None
        and action.text() == "Connect"
        and not action.isChecked()
    )
    action.trigger()  # Connect: the device shown in the picker
    qtbot.waitUntil(lambda: window.mode == "live", timeout=20000)
    assert action.text() == "Disconnect"


def test_the_grid_stays_under_a_board_that_sinks(make_window, qtbot):
    """Live, a drift in height (−2.6 m up) put the board under the grid and the view ended empty:
    the grid steps down under it, and comes back to the ground when the board does."""
    from pyqtgraph.Qt import QtGui

    from imuscope.core.frames import gl_to_enu

    window = make_window(start_live=False)
    scene = window.scene

    def grid_height_m():
        origin = scene.grid.transform().map(QtGui.QVector3D(0.0, 0.0, 0.0))
        return float(gl_to_enu(np.array([origin.x(), origin.y(), origin.z()]))[2])

    identity = np.array([1.0, 0.0, 0.0, 0.0])
    scene.set_pose(identity, np.array([0.3, -0.2, 0.0]))
    assert grid_height_m() == 0.0  # a board on the ground: the grid is the ground
    scene.set_pose(identity, np.array([4.0, 1.0, -2.6]))
    assert -3.2 < grid_height_m() < -2.6  # under the sunken board, not 2.6 m above it
    _shot(window, "grid-under-a-sunken-board.png")
    scene.set_pose(identity, np.array([4.0, 1.0, 1.5]))
    assert grid_height_m() == 0.0  # a board above the ground leaves the grid on the ground


def test_a_detector_chosen_for_one_log_is_said_to_carry_over_to_the_next(
    replay, walk_log, write_sim_log, tmp_path, qtbot
):
    window = replay(walk_log)
    assert "chosen before" not in window.banner_text()  # the defaults: nothing to say
    window.set_zupt_preset("foot")  # chosen for the walk
    qtbot.waitUntil(lambda: window.loaded.zupt_preset == "foot", timeout=60000)
    other = write_sim_log(tmp_path / "figure8.csv", "figure8", 8.0, 5)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([str(other)])
    text = window.banner_text()
    assert (
        "figure8.csv is processed with what was chosen before" in text
        and "foot-mounted detector" in text
    )
    _shot(window, "replay-carried-settings.png")
    assert window.banner.action_button.text() == "Use the defaults"
    window.banner.action_button.click()
    qtbot.waitUntil(lambda: window.loaded.zupt_preset == "auto", timeout=60000)
    assert window.settings.zupt_preset == "auto" and window.settings.engine == "default"
