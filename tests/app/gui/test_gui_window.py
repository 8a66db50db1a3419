"""The desktop app, on real OpenGL (Xvfb + Mesa llvmpipe under `make test`; skipped without a display).

What a user would check: the window starts on the simulator and draws; the board turns on screen
and points the right way (North is up on a top-down view); dropping a log loads it and the
transport moves the one cursor the plots and the 3D view share; a bad file says what is wrong and
the app carries on; settings survive a restart; the Record button writes a valid CSV v1 log.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")
from pyqtgraph.Qt import QtCore, QtGui  # noqa: E402

from imuscope.app.gui.main_window import FIRST_RUN_HINT  # noqa: E402
from imuscope.app.gui.scene3d import AXIS_LENGTH_M, BOARD_SIZE_M  # noqa: E402
from imuscope.app.settings import load_settings  # noqa: E402
from imuscope.core.frames import ENU_TO_GL, quat_from_axis_angle  # noqa: E402

SIM_URL = "sim://?scenario=rotate&realtime=1&seed=3"


def _framebuffer(window) -> np.ndarray:
    image = window.scene.render_image().convertToFormat(QtGui.QImage.Format.Format_RGB888)
    width, height = image.width(), image.height()
    data = np.frombuffer(image.constBits(), dtype=np.uint8, count=image.sizeInBytes())
    return (
        data.reshape(height, image.bytesPerLine())[:, : width * 3].reshape(height, width, 3).copy()
    )


def _drop(window, paths) -> None:
    mime = QtCore.QMimeData()
    mime.setUrls([QtCore.QUrl.fromLocalFile(str(p)) for p in paths])
    position = QtCore.QPointF(window.width() / 2, window.height() / 2)
    with warnings.catch_warnings():  # PySide marks the only Qt 6 constructor as deprecated
        warnings.simplefilter("ignore", DeprecationWarning)
        enter = QtGui.QDragEnterEvent(
            position.toPoint(),
            QtCore.Qt.DropAction.CopyAction,
            mime,
            QtCore.Qt.MouseButton.LeftButton,
            QtCore.Qt.KeyboardModifier.NoModifier,
        )
    window.dragEnterEvent(enter)
    assert enter.isAccepted(), "the window refused a drag of local files"
    drop = QtGui.QDropEvent(
        position,
        QtCore.Qt.DropAction.CopyAction,
        mime,
        QtCore.Qt.MouseButton.LeftButton,
        QtCore.Qt.KeyboardModifier.NoModifier,
    )
    window.dropEvent(drop)


def test_window_starts_on_the_simulator_and_draws(make_window, qtbot, monkeypatch):
    import imuscope.core.devices

    # No 1056 attached: only the simulators are listed.
    monkeypatch.setattr(
        imuscope.core.devices,
        "available_devices",
        lambda: [("sim://?scenario=mixed", "simulated 1056")],
    )
    window = make_window()
    assert window.mode == "live"
    assert window.live.url.startswith("sim://")
    assert window.banner_text() == FIRST_RUN_HINT
    qtbot.waitUntil(
        lambda: window.stats.frames >= 10 and window.plot_buffer.count >= 100, timeout=20000
    )
    assert "SIM-1056" in window.device_label.text()
    # The accelerometer curve holds the samples that arrived (≈ 1 g on one axis at rest).
    acc_norm = np.linalg.norm([window.plot_buffer.column(f"acc_g_{a}") for a in "xyz"], axis=0)
    assert np.nanmedian(acc_norm) == pytest.approx(1.0, abs=0.05)


def test_3d_view_pixels_change_when_the_board_turns(make_window, qtbot):
    window = make_window(start_live=False)
    scene = window.scene
    scene.set_pose(np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3))
    before = _framebuffer(window)
    scene.set_pose(quat_from_axis_angle(np.array([1.0, 1.0, 0.0]), np.deg2rad(70.0)), np.zeros(3))
    after = _framebuffer(window)
    changed = np.any(np.abs(before.astype(int) - after.astype(int)) > 30, axis=2)
    assert changed.sum() > 500, f"only {changed.sum()} pixels changed when the board turned"
    # and the view is not a black (or one-colour) image
    assert len(np.unique(after.reshape(-1, 3), axis=0)) > 20


def _reddish(pixel) -> bool:
    r, g, b = (int(v) for v in pixel)
    return r > 150 and r > g + 60 and r > b + 60


@pytest.mark.parametrize("yaw_deg, expected", [(0.0, "right"), (90.0, "up")])
def test_board_x_axis_points_the_right_way_on_a_top_down_view(make_window, yaw_deg, expected):
    """Looking straight down with North up the screen (a map), the sensor x axis (red) must
    point right when the board's x is East, and up when it is North."""
    window = make_window(start_live=False)
    scene = window.scene
    for item in [scene.compass_labels, scene.compass_north]:
        item.setVisible(False)  # the compass rose's red N would be in the picture too
    scene.follow_device = True
    quat = quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), np.deg2rad(yaw_deg))
    scene.set_pose(quat, np.zeros(3))
    scene.set_vectors(None, None, None)
    scene.opts.update(distance=2.0, elevation=90.0, azimuth=0.0, fov=60.0)
    image = _framebuffer(window)
    height, width = image.shape[:2]
    # Camera geometry, independent of the scene code: fov is the horizontal field of view.
    pixels_per_m = (width / 2) / (
        scene.opts["distance"] * np.tan(np.deg2rad(scene.opts["fov"] / 2))
    )
    along = 0.5 * (BOARD_SIZE_M[0] / 2 + AXIS_LENGTH_M)  # between the board's edge and the tip
    cx, cy = width / 2, height / 2
    right = (int(round(cy)), int(round(cx + along * pixels_per_m)))
    up = (int(round(cy - along * pixels_per_m)), int(round(cx)))

    def red_near(row_col) -> bool:
        row, col = row_col
        patch = image[row - 3 : row + 4, col - 3 : col + 4].reshape(-1, 3)
        return any(_reddish(p) for p in patch)

    assert red_near(right if expected == "right" else up), f"no red x axis {expected} of the board"
    assert not red_near(up if expected == "right" else right)

    # The item transform is ENU_TO_GL · R(q), R from scipy (an independent rotation library).
    matrix = np.array(scene.board.transform().data()).reshape(4, 4).T  # Qt stores column-major
    expected_rotation = ENU_TO_GL @ Rotation.from_euler("z", yaw_deg, degrees=True).as_matrix()
    np.testing.assert_allclose(matrix[:3, :3], expected_rotation, atol=1e-6)


def test_dropping_a_log_loads_it_and_the_transport_moves_the_shared_cursor(
    make_window, qtbot, sim_log
):
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        _drop(window, [sim_log])
    assert window.mode == "replay"
    loaded = window.loaded
    assert len(loaded.block) == len(loaded.results) > 2000
    start = window.clock.start_s
    assert window.plots.cursor_time_s == pytest.approx(start)

    # Step: one sample forward; every plot's cursor and the slider follow.
    window.replay.step(1)
    assert window.clock.position_s == pytest.approx(loaded.block.time_s[1])
    assert all(c.value() == pytest.approx(loaded.block.time_s[1]) for c in window.plots.cursors)

    # Play at 10×: the time moves on, the cursor with it.
    window.transport.set_speed(10.0)
    QtCore.QTimer.singleShot(0, window.toggle_play)
    qtbot.waitUntil(lambda: window.clock.position_s > start + 1.0, timeout=20000)
    window.toggle_play()
    assert not window.clock.playing
    assert window.plots.cursor_time_s == pytest.approx(window.clock.position_s)
    assert window.transport.slider.value() > 0

    # Scrub the plot: drag one plot's cursor → the clock and the board move there.
    target = start + 7.5
    window.plots.cursors[2].setValue(target)  # what a mouse drag does (sigPositionChanged)
    assert window.clock.position_s == pytest.approx(target)
    index = window.clock.index()
    from imuscope.app.gui.scene3d import board_gl_matrix

    board = np.array(window.scene.board.transform().data()).reshape(4, 4).T
    np.testing.assert_allclose(
        board, board_gl_matrix(loaded.results.quat[index], loaded.results.pos_m[index]), atol=1e-9
    )
    assert all(c.value() == pytest.approx(target) for c in window.plots.cursors)

    # Seek from the slider.
    window.replay.seek(start + 3.0)
    assert window.plots.cursor_time_s == pytest.approx(start + 3.0)
    assert str(sim_log.resolve()) in load_settings_after_close(window)


def test_dropping_several_logs_lists_each_and_processes_the_chosen_one(
    make_window, qtbot, sim_log, tmp_path
):
    from imuscope.core.logs import CsvV1Writer
    from imuscope.core.simulator import simulate

    second = tmp_path / "walk.csv"
    writer = CsvV1Writer(second, {"device": "PhidgetSpatial 3/3/3 1056", "data_interval_ms": 4})
    writer.write(simulate("walk", duration_s=5.0, seed=2))
    writer.close()
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        _drop(window, [sim_log, second])
    listed = [window.replay.log_choice.itemData(i) for i in range(window.replay.log_choice.count())]
    assert listed == [str(sim_log), str(second)]
    assert window.loaded.path == sim_log
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.log_choice.activated.emit(1)  # the user picks the second log
    assert window.loaded.path == second
    assert window.loaded.block.time_s[-1] - window.loaded.block.time_s[0] == pytest.approx(
        5.0, abs=0.05
    )


def test_exported_results_are_the_file_process_writes_and_a_failed_export_keeps_the_last(
    make_window, qtbot, sim_log, tmp_path, monkeypatch
):
    import errno

    import imuscope.core.logs.results_csv
    from imuscope.app.cli import main as cli

    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([sim_log])
    exported = tmp_path / "from-the-app.csv"
    with qtbot.waitSignal(window.exports.results_exported, timeout=30000):
        window.exports.export_results_csv(str(exported))
    # Loaded logs are processed offline; the same options on the command line give the same file.
    by_cli = tmp_path / "from-process.csv"
    assert (
        cli(
            [
                "process",
                str(sim_log),
                "--out",
                str(by_cli),
                "--offline",
                "--engine",
                window.loaded.engine,
            ]
        )
        == 0
    )
    assert exported.read_bytes() == by_cli.read_bytes()
    assert "gyro_bias_x_dps" in exported.read_text().splitlines()[0]  # diagnostics included
    assert f"{len(window.loaded.results):,} rows" in window.statusBar().currentMessage()

    def disk_full(results, path, **kwargs):
        Path(path).write_bytes(b"time_s,qw")  # a few bytes, then the disk is full
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    write_results_csv = imuscope.core.logs.results_csv.write_results_csv
    monkeypatch.setattr(imuscope.core.logs.results_csv, "write_results_csv", disk_full)
    before = exported.read_bytes()
    window.exports.export_results_csv(str(exported))
    qtbot.waitUntil(lambda: "Cannot export" in window.banner_text(), timeout=30000)
    assert str(exported) in window.banner_text() and "No space left" in window.banner_text()
    assert exported.read_bytes() == before  # the earlier export is intact
    assert sorted(p.name for p in tmp_path.iterdir()) == ["from-process.csv", "from-the-app.csv"]

    # Quitting right after asking for an export finishes the file instead of dropping it.
    monkeypatch.setattr(
        imuscope.core.logs.results_csv, "write_results_csv", write_results_csv
    )  # the disk has room again
    on_quit = tmp_path / "on-quit.csv"
    window.exports.export_results_csv(str(on_quit))
    window.close()
    assert on_quit.read_bytes() == by_cli.read_bytes()


def test_dropping_a_dataset_folder_lists_its_logs_and_skips_the_rest(
    make_window, qtbot, sim_log, tmp_path
):
    import shutil

    folder = tmp_path / "dataset"
    (folder / "session-2").mkdir(parents=True)
    (folder / ".cache").mkdir()
    shutil.copy(sim_log, folder / "a-figure8.csv")
    shutil.copy(sim_log, folder / "session-2" / "b-again.csv")
    shutil.copy(sim_log, folder / ".cache" / "hidden.csv")
    (folder / "README.md").write_text("# my recordings\n")
    (folder / "LICENSE.txt").write_text("Attribution 4.0 International\n")
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        _drop(window, [folder])
    listed = [window.replay.log_choice.itemData(i) for i in range(window.replay.log_choice.count())]
    assert listed == [str(folder / "a-figure8.csv"), str(folder / "session-2" / "b-again.csv")]
    assert window.loaded.path == folder / "a-figure8.csv"
    assert window.banner.kind != "error" or not window.banner.isVisible()
    message = window.statusBar().currentMessage()
    assert "skipped 2 files" in message and "README.md" in message and "LICENSE.txt" in message

    empty = tmp_path / "notes"
    empty.mkdir()
    (empty / "todo.md").write_text("nothing here\n")
    _drop(window, [empty])
    assert (
        window.banner.kind == "error"
        and "No logs in" in window.banner_text()
        and str(empty) in window.banner_text()
    )
    assert window.loaded.path == folder / "a-figure8.csv"  # the replay carries on


def load_settings_after_close(window) -> list[str]:
    window.save_settings()
    return load_settings().recent_files


def test_a_bad_file_says_what_is_wrong_and_the_app_keeps_running(
    make_window, qtbot, tmp_path, sim_log
):
    bad = tmp_path / "broken.csv"
    bad.write_text(
        "# imuscope log v1\ntime_s,acc_x_g,acc_y_g,acc_z_g\n0.004,0.1,0.2,1.0\nabc,0.1,0.2,1.0\n"
    )
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.load_failed, timeout=30000):
        window.replay.open_files([bad])
    message = window.banner_text()
    assert "broken.csv" in message and ":4" in message, message  # the file and the line
    assert window.banner.kind == "error"
    missing = tmp_path / "nowhere.csv"
    window.replay.open_files([missing])
    assert "no such file" in window.banner_text()
    # Still alive: a good log loads after the bad ones.
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([sim_log])
    assert window.mode == "replay"


def test_settings_are_restored_across_two_starts(make_window, qtbot, config_dir):
    first = make_window(start_live=False)
    first.set_plot_window(30.0)
    first.engine_box.setCurrentIndex(first.engine_box.count() - 1)
    first.engine_box.activated.emit(first.engine_box.count() - 1)
    engine = first.settings.engine
    first.addDockWidget(QtCore.Qt.DockWidgetArea.LeftDockWidgetArea, first.plots_dock)
    first.resize(1200, 800)
    qtbot.wait(50)
    first.close()
    assert (config_dir / "settings.json").exists()

    second = make_window(size=None, start_live=False)
    assert second.settings.plot_window_s == 30.0
    assert second.settings.engine == engine
    assert second.engine_box.currentData() == engine
    assert second.dockWidgetArea(second.plots_dock) == QtCore.Qt.DockWidgetArea.LeftDockWidgetArea
    assert (second.width(), second.height()) == (1200, 800)


def test_record_from_the_toolbar_writes_a_valid_csv_v1_log(
    make_window, qtbot, tmp_path, monkeypatch
):
    from pyqtgraph.Qt import QtWidgets

    from imuscope.core.logs import open_log

    window = make_window(device_url=SIM_URL)
    window.settings.record_dir = str(tmp_path / "default-folder")
    chosen = tmp_path / "chosen" / "my-walk"  # the user types a name without the extension
    asked = []

    def save_dialog(parent, title, suggestion, filters):
        asked.append(suggestion)
        return str(chosen), filters.split(";;")[0]

    monkeypatch.setattr(QtWidgets.QFileDialog, "getSaveFileName", save_dialog)
    qtbot.waitUntil(
        lambda: window.live is not None and window.live.ring.total_samples > 0, timeout=20000
    )
    window.recording.record_action.trigger()
    # The dialog was prefilled with an automatic name in the recording folder.
    assert len(asked) == 1
    suggested = Path(asked[0])
    assert suggested.parent == tmp_path / "default-folder" and suggested.name.startswith(
        "imuscope-"
    )
    assert suggested.suffix == ".csv"
    assert window.recording.record_action.isChecked()
    qtbot.waitUntil(
        lambda: window.live.recorder is not None and window.live.recorder.samples_written >= 250,
        timeout=20000,
    )
    window.recording.update_label()
    assert "my-walk.csv" in window.recording.record_label.text()
    window.recording.record_action.trigger()
    assert not window.recording.record_action.isChecked()
    log = chosen.with_name("my-walk.csv")
    assert log.is_file()
    assert window.settings.record_dir == str(log.parent)  # next time the dialog opens there
    assert log.read_text().splitlines()[0] == "# imuscope log v1"
    reader = open_log(log)
    block = reader.read_all()
    assert reader.header.get("serial") == "SIM-1056"
    assert len(block) >= 250
    assert np.all(np.diff(block.time_s) >= 0)
    assert np.nanmedian(np.linalg.norm(block.acc_g, axis=1)) == pytest.approx(1.0, abs=0.05)

    # Cancelling the dialog records nothing and leaves the button up.
    monkeypatch.setattr(QtWidgets.QFileDialog, "getSaveFileName", lambda *a, **k: ("", ""))
    window.recording.record_action.trigger()
    assert not window.recording.record_action.isChecked() and window.live.recorder is None


def test_record_to_a_path_needs_no_dialog(make_window, qtbot, tmp_path):
    window = make_window(device_url=SIM_URL)
    qtbot.waitUntil(
        lambda: window.live is not None and window.live.ring.total_samples > 0, timeout=20000
    )
    path = window.recording.record_to(tmp_path / "direct.csv")
    assert path == tmp_path / "direct.csv" and window.recording.record_action.isChecked()
    qtbot.waitUntil(lambda: window.live.recorder.samples_written >= 50, timeout=20000)
    recorder = window.recording.stop_recording()
    assert recorder.error is None and recorder.samples_written >= 50
    assert path.read_text().startswith("# imuscope log v1")


def _axis_texts(axis) -> list[str]:
    image = QtGui.QImage(400, 400, QtGui.QImage.Format.Format_ARGB32)
    painter = QtGui.QPainter(image)
    try:
        _axis, _ticks, texts = axis.generateDrawSpecs(painter)
    finally:
        painter.end()
    return [text for _rect, _flags, text in texts]


def _shown_plot_panel(qtbot):
    from imuscope.app.gui.plots import PlotPanel

    panel = PlotPanel()
    qtbot.addWidget(panel)
    panel.resize(820, 880)
    panel.show()
    qtbot.waitExposed(panel)
    return panel


def test_live_plots_label_every_flag_lane_and_count_time_in_seconds(qtbot, qt_warnings):
    from imuscope.core.session.buffers import RollingColumns
    from imuscope.core.session.plot_table import PLOTS, all_columns

    panel = _shown_plot_panel(qtbot)
    buffer = RollingColumns(3000, all_columns())
    time_s = 100.0 + np.arange(2800) * 0.004
    buffer.append(
        {"time_s": time_s, "acc_g_x": np.sin(time_s), "flag_mag_dropout": (time_s % 1.0) < 0.03}
    )
    panel.begin_live(10.0)
    assert set(panel.update_live(buffer)) == set(
        panel.shown_keys
    )  # all but the truth plot: live has no truth
    assert set(panel.shown_keys) == {spec.key for spec in PLOTS if not spec.needs_truth}

    flags = next(spec for spec in PLOTS if spec.lanes)
    assert sorted(_axis_texts(panel.plots["flags"].getAxis("left"))) == sorted(
        ch.label for ch in flags.channels
    )
    ticks = [
        float(text.replace("−", "-"))
        for text in _axis_texts(panel.plots["flags"].getAxis("bottom"))
    ]
    assert ticks and all(-10.0 <= t <= 0.0 for t in ticks), (
        ticks
    )  # seconds before the newest sample
    # The newest sample is drawn at x = 0, the curve ends there.
    item = panel.items["acc"]
    assert item.x[-1] == pytest.approx(0.0, abs=0.05) and item.x[0] >= -11.5
    # Round robin: three plots per call, every plot within a full turn.
    seen, turn = set(), -(-len(panel.shown_keys) // 3)
    for _ in range(turn):
        seen |= set(panel.update_live(buffer, 3))
    assert seen == set(panel.shown_keys)


def test_a_silence_breaks_the_flag_lanes_instead_of_dipping_them(qtbot, qt_warnings):
    from imuscope.core.session.buffers import RollingColumns
    from imuscope.core.session.plot_table import PLOTS, all_columns
    from imuscope.app.gui.plots import LANE_FILL, LANE_HEIGHT

    panel = _shown_plot_panel(qtbot)
    flags = next(spec for spec in PLOTS if spec.lanes)
    buffer = RollingColumns(3000, all_columns())
    for start in (0.0, 3.0):  # 2 s of samples, a 1 s silence, 2 s more
        time_s = start + np.arange(500) * 0.004
        buffer.append(
            {"time_s": time_s, **{name: np.ones(500, bool) for name in panel.columns[flags.key]}},
            break_gaps_s=0.25,
        )
    panel.begin_live(10.0)
    panel.update_live(buffer)
    item = panel.items[flags.key]
    for lane, y in enumerate(item.columns):
        drawn = y[np.isfinite(y)]
        assert drawn.size and np.allclose(
            drawn, lane * LANE_HEIGHT + LANE_FILL
        )  # set all along, no dip
    assert any(np.isnan(y).any() for y in item.columns)  # the silence is a break in the curves


def test_a_foot_mounted_walk_offers_the_foot_detector_and_it_closes_the_loop(make_window, qtbot):
    from tests.support.data import shared_data

    walk = shared_data() / "xio-gait" / "short_walk.csv"
    if not walk.exists():
        pytest.skip(f"shared data file {walk} not found (set IMUSCOPE_SHARED_DATA)")
    window = make_window(start_live=False)
    window.set_zupt_preset(
        "hand"
    )  # the advice is the hand-held detector's (the automatic one chooses itself)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([walk])
    hand = window.loaded.results
    assert window.settings.zupt_preset == "hand"
    assert "foot-mounted walk" in window.banner_text() and window.banner.action_button.isVisible()
    assert np.linalg.norm(hand.pos_m[-1]) > 5.0  # the hand-held detector misses the stances

    window.banner.action_button.click()  # "Use foot-mounted ZUPT"
    qtbot.waitUntil(lambda: window.loaded.zupt_preset == "foot", timeout=60000)
    foot = window.loaded.results
    assert np.linalg.norm(foot.pos_m[-1]) < 0.5  # the walk ends where it began
    assert foot.stationary.mean() > hand.stationary.mean() + 0.1
    assert window.banner_text() == ""
    assert window.zupt_preset_actions["foot"].isChecked()
    assert "ZUPT foot" in window.counters_label.text()
    window.close()
    assert load_settings().zupt_preset == "foot"

    # the toolbar's ZUPT button carries the detector menu; choosing "hand" there goes back
    again = make_window(start_live=False)
    button = again.main_toolbar.widgetForAction(again.zupt_action)
    assert button.menu() is again.zupt_menu and again.zupt_preset_actions["foot"].isChecked()
    with qtbot.waitSignal(again.replay.log_loaded, timeout=60000):
        again.replay.open_files([walk])
    # nothing to advise (the foot detector is in use), but what carried over from before is said
    assert "processed with what was chosen before: foot-mounted detector" in again.banner_text()
    assert "foot-mounted walk" not in again.banner_text()  # the advice of the first load
    index = again.compare_choice.findData("seed")  # a second engine's trail beside the first
    again.compare_choice.setCurrentIndex(index)
    again.compare_choice.activated.emit(index)
    qtbot.waitUntil(lambda: "seed" in again.loaded.compare_results, timeout=60000)
    seed_foot_end = again.loaded.compare_results["seed"].pos_m[-1].copy()
    again.zupt_preset_actions["hand"].trigger()
    qtbot.waitUntil(lambda: again.loaded.zupt_preset == "hand", timeout=60000)
    assert np.linalg.norm(again.loaded.results.pos_m[-1]) > 5.0
    assert "foot-mounted walk" in again.banner_text()
    # the comparison trail is recomputed with the hand detector too, not left from the foot one
    qtbot.waitUntil(lambda: "seed" in again.loaded.compare_results, timeout=60000)
    assert np.linalg.norm(again.loaded.compare_results["seed"].pos_m[-1] - seed_foot_end) > 1.0


def test_live_a_foot_mounted_walk_gets_the_same_offer(make_window, qtbot):
    from imuscope.core.devices.replay import replay_url_for
    from tests.support.data import shared_data

    walk = shared_data() / "xio-gait" / "short_walk.csv"
    if not walk.exists():
        pytest.skip(f"shared data file {walk} not found (set IMUSCOPE_SHARED_DATA)")
    # the walk streamed as a live device, in a loop, 4x faster than it was recorded
    window = make_window(device_url=replay_url_for(walk, speed=4.0, loop=True))
    assert window.mode == "live"
    window.set_zupt_preset(
        "hand"
    )  # the advice is the hand detector's (the automatic one finds a walk itself)
    qtbot.waitUntil(lambda: "foot-mounted walk" in window.banner_text(), timeout=60000)
    assert "over the last 30 s" in window.banner_text()
    assert window.live_view.zupt_params.gyro_threshold_dps == 8.0
    window.banner.action_button.click()
    assert (
        window.mode == "live"
        and window.settings.zupt_preset == "foot"
        and window.banner_text() == ""
    )
    assert (
        window.live_view.zupt_params.gyro_threshold_dps == 60.0
    )  # the live pipeline was rebuilt with it


def test_another_listed_log_is_compared_as_this_one_is_processed(
    make_window, qtbot, tmp_path, write_sim_log
):
    from imuscope.core.frames import enu_to_gl

    first = write_sim_log(tmp_path / "trial-1.csv", "figure8", 10.0, seed=1)
    second = write_sim_log(tmp_path / "trial-2.csv", "figure8", 10.0, seed=2)
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([first, second])
    assert window.compare_choice.findData(f"@log:{first}") < 0  # not the log on screen
    # listing the engines again (as the start-up does after the first frame, which a fast load can
    # beat) keeps what the loaded log offered
    window._fill_engine_boxes()
    assert window.compare_choice.findData("@reference") >= 0
    index = window.compare_choice.findData(f"@log:{second}")
    assert window.compare_choice.itemText(index) == "compare: log trial-2.csv"
    assert not window.compare_choice.itemIcon(
        index
    ).isNull()  # the second trail's colour as its legend
    window.compare_choice.setCurrentIndex(index)
    window.compare_choice.activated.emit(index)
    qtbot.waitUntil(lambda: window.scene.trail_compare.visible(), timeout=60000)
    key = f"@log:{second}"
    # another engine on screen: the other trial is processed again with it, not left as it was
    before = window.loaded.compare_results[key]
    window.engine_box.activated.emit(window.engine_box.findData("seed"))
    qtbot.waitUntil(
        lambda: (
            window.loaded.engine == "seed"
            and window.loaded.compare_results.get(key, before) is not before
        ),
        timeout=60000,
    )
    assert not np.allclose(window.loaded.compare_results[key].pos_m, before.pos_m, atol=1e-3)
    qtbot.waitUntil(lambda: window.scene.trail_compare.visible(), timeout=10000)
    trail = np.asarray(window.scene.trail_compare.pos, dtype=float)
    # the other trial, read and processed as this one is (engine, ZUPT detector)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.load_log(str(second))
    expected = enu_to_gl(window.loaded.results.pos_m)
    np.testing.assert_allclose(
        trail, expected[:: int(np.ceil(len(expected) / len(trail)))][: len(trail)], atol=1e-9
    )
    # now the first trial is the other one
    assert (
        window.compare_choice.findData(f"@log:{first}") >= 0
        and window.compare_choice.findData(f"@log:{second}") < 0
    )
