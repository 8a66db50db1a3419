"""The window's controls, each doing what its label says (real window, real OpenGL under Xvfb).

Device picker and Connect, the data interval, Zero gyro (its outcome, not just its request),
Reset position live and on a replay, changing the engine of a loaded log, cancelling a load, the
trajectory tail, the PNG exports and the calibration wizards opened from the menu.
"""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")
from pyqtgraph.Qt import QtGui, QtWidgets  # noqa: E402

from imuscope.core.logs import open_log  # noqa: E402

REST_URL = "sim://?scenario=rest&realtime=1&seed=4"
WALK_URL = "sim://?scenario=walk&realtime=1&seed=4"


def _device_index(window, url: str) -> int:
    for i in range(window.device_box.count()):
        if window.device_box.itemData(i) == ("device", url):
            return i
    raise AssertionError(f"{url} is not in the device picker")


def _open_dialogs() -> list:
    """The dialogs (wizards) on screen."""
    return [
        w
        for w in QtWidgets.QApplication.topLevelWidgets()
        if isinstance(w, QtWidgets.QDialog) and w.isVisible()
    ]


def test_the_device_picker_switches_the_simulator_and_connect_toggles_the_stream(
    make_window, qtbot
):
    window = make_window(device_url=REST_URL)
    assert window.mode == "live" and window.live.url == REST_URL
    walk = "sim://?scenario=walk&realtime=1"
    window.device_box.activated.emit(
        _device_index(window, walk)
    )  # the user picks "Simulator: walk"
    assert window.live.url == walk
    qtbot.waitUntil(lambda: window.plot_buffer.count > 50, timeout=20000)
    reader = window.live.reader

    window.connect_action.trigger()  # Disconnect
    assert window.mode == "idle" and window.live is None
    assert not reader.running  # the reader thread has ended
    assert (
        window.connect_action.text() == "Connect" and not window.recording.record_action.isEnabled()
    )

    window.connect_action.trigger()  # Connect again: the device shown in the picker
    assert window.mode == "live" and window.live.url == walk
    assert window.connect_action.text() == "Disconnect"


@pytest.mark.parametrize(
    "url", [REST_URL, REST_URL + "&usb=1"], ids=["simulator", "simulator-through-usb-driver"]
)
def test_the_data_interval_groups_the_live_stream_like_the_vendor_library(make_window, qtbot, url):
    window = make_window(device_url=url)
    qtbot.waitUntil(lambda: window.plot_buffer.count > 120, timeout=20000)
    assert np.median(np.diff(window.plot_buffer.time()[-100:])) == pytest.approx(0.004, abs=1e-6)
    raw_noise_g = np.nanstd(window.plot_buffer.column("acc_g_z")[-100:])

    window.interval_box.activated.emit(window.interval_box.findData(16.0))
    assert window.live.device.info.data_interval_ms == 16.0
    before = window.plot_buffer.count
    qtbot.waitUntil(lambda: window.plot_buffer.count > before + 50, timeout=20000)
    steps = np.diff(window.plot_buffer.time()[-40:])
    assert np.median(steps) == pytest.approx(0.016, abs=1e-6)
    # four samples averaged into each event: the accelerometer's noise falls by about √4 = 2
    assert np.nanstd(window.plot_buffer.column("acc_g_z")[-40:]) < 0.75 * raw_noise_g
    # what the wizards read and what a recording writes stays every raw 4 ms sample
    assert np.median(np.diff(window.live.ring.latest(0.5).time_s)) == pytest.approx(0.004, abs=1e-6)
    qtbot.waitUntil(
        lambda: window.live.update_rate() == pytest.approx(62.5, rel=0.15), timeout=10000
    )
    window._update_status()
    assert window.rate_label.text().endswith("/ 62 Hz")


def test_zero_gyro_shows_the_new_offsets_at_rest_and_says_why_it_refused_in_motion(
    make_window, qtbot
):
    window = make_window(device_url=REST_URL)
    qtbot.waitUntil(lambda: window.plot_buffer.count > 50, timeout=20000)
    window.zero_gyro_action.trigger()
    assert "keep the board still" in window.statusBar().currentMessage()
    qtbot.waitUntil(
        lambda: window.statusBar().currentMessage().startswith("Gyro zeroed: offsets"),
        timeout=15000,
    )
    offsets = window.live.device.info.calibration["host"]["gyro_offsets_dps"]
    assert 0.02 < np.max(np.abs(offsets)) < 0.1  # the simulator's 0.04–0.06 °/s bias, measured

    window.connect_device(WALK_URL)

    def walking():
        gyro = np.column_stack([window.plot_buffer.column(f"gyro_dps_{a}")[-25:] for a in "xyz"])
        return window.plot_buffer.count > 25 and np.nanmax(np.abs(gyro)) > 30.0

    qtbot.waitUntil(walking, timeout=20000)  # the walk begins after 2 s standing
    window.zero_gyro_action.trigger()
    qtbot.waitUntil(lambda: "refused" in window.banner_text(), timeout=15000)
    assert "moved" in window.banner_text() and window.banner.kind == "warning"
    assert window.live.device.info.calibration["host"]["gyro_offsets_dps"] == [
        0.0,
        0.0,
        0.0,
    ]  # kept


def test_zeroing_while_recording_goes_on_in_a_new_file_from_the_new_offsets(
    make_window, qtbot, tmp_path
):
    window = make_window(device_url=REST_URL)
    qtbot.waitUntil(lambda: window.plot_buffer.count > 50, timeout=20000)
    path = window.recording.record_to(tmp_path / "zeroed.csv")
    qtbot.waitUntil(lambda: window.live.recorder.samples_written > 100, timeout=20000)
    window.zero_gyro_action.trigger()
    qtbot.waitUntil(
        lambda: window.statusBar().currentMessage().startswith("Gyro zeroed: offsets"),
        timeout=15000,
    )
    assert (
        window.statusBar()
        .currentMessage()
        .endswith("the recording goes on in a new file with them")
    )
    recorder = window.live.recorder
    qtbot.waitUntil(lambda: len(recorder.paths) == 2, timeout=5000)
    count = recorder.samples_written
    qtbot.waitUntil(lambda: recorder.samples_written > count + 100, timeout=20000)
    window.recording.stop_recording()
    before, after = (open_log(p) for p in (path, tmp_path / "zeroed-2.csv"))
    offsets = window.live.device.info.calibration["host"]["gyro_offsets_dps"]
    assert before.header["calibration"]["host"]["gyro_offsets_dps"] == [0.0, 0.0, 0.0]
    assert after.header["calibration"]["host"]["gyro_offsets_dps"] == offsets
    assert (
        np.abs(after.read_all().gyro_dps.mean(axis=0)).max() < 0.03
    )  # its samples carry them: centred on 0


def test_reset_position_puts_the_board_back_at_the_origin_live_and_on_a_replay(
    make_window, qtbot, sim_log
):
    from imuscope.app.gui.scene3d import board_gl_matrix

    window = make_window(device_url=WALK_URL)
    qtbot.waitUntil(lambda: np.linalg.norm(window.live_view.last["pos"]) > 0.5, timeout=30000)
    window.reset_position_action.trigger()
    assert window.live_view.trail_buffer.count == 0
    count = window.plot_buffer.count
    qtbot.waitUntil(lambda: window.plot_buffer.count > count + 10, timeout=10000)
    assert np.linalg.norm(window.live_view.last["pos"]) < 0.3  # walking on from the origin

    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([sim_log])
    window.replay.seek(window.clock.start_s + 6.0)
    index = window.clock.index()
    assert np.linalg.norm(window.loaded.results.pos_m[index]) > 0.05
    window.reset_position_action.trigger()
    board = np.array(window.scene.board.transform().data()).reshape(4, 4).T
    np.testing.assert_allclose(
        board, board_gl_matrix(window.loaded.results.quat[index], np.zeros(3)), atol=1e-9
    )
    assert window.plots.cursor_time_s == pytest.approx(window.clock.position_s)


def test_changing_the_engine_reprocesses_the_loaded_log(make_window, qtbot, sim_log):
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([sim_log])
    first_engine, first = window.loaded.engine, window.loaded.results
    # "default" says what it stands for, in the picker and, resolved, in the status bar
    from imuscope.core.fusion import DEFAULT_OFFLINE, DEFAULT_ONLINE

    assert (
        first_engine == "ins" and window.loaded.mounting["mounting"]["kind"]
    )  # the auto default, and why
    default_text = window.engine_box.itemText(window.engine_box.findData("default"))
    assert DEFAULT_ONLINE in default_text and DEFAULT_OFFLINE in default_text
    window._update_status()
    assert "engine ins (auto: " in window.counters_label.text()  # what ran, and why
    other = next(
        window.engine_box.itemData(i)
        for i in range(window.engine_box.count())
        if window.engine_box.itemData(i) not in (first_engine, "fusion", "default")
    )
    window.engine_box.activated.emit(window.engine_box.findData(other))
    qtbot.waitUntil(lambda: window.loaded.engine == other, timeout=60000)
    assert window.loaded.results is not first
    assert not np.allclose(window.loaded.results.quat, first.quat, atol=1e-6)
    window._update_status()
    assert f"engine {other}" in window.counters_label.text()
    assert window.settings.engine == other


def test_cancelling_a_load_keeps_the_window_as_it_was(make_window, qtbot, tmp_path, write_sim_log):
    path = write_sim_log(tmp_path / "long.csv", "mixed", 300.0, seed=5)
    window = make_window(start_live=False)
    loaded = []
    window.replay.log_loaded.connect(loaded.append)
    window.replay.open_files([path])
    assert window.replay.progress.isVisible() and window.replay.cancel_button.isVisible()
    window.replay.cancel_button.click()
    assert not window.replay.progress.isVisible() and not window.replay.cancel_button.isVisible()
    qtbot.wait(3000)  # the worker notices at its next chunk and its result is dropped
    assert loaded == [] and window.mode == "idle" and window.loaded is None


def test_the_trajectory_tail_shows_only_the_chosen_seconds(make_window, qtbot, sim_log):
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([sim_log])
    window.replay_tail_action.trigger()  # a replay draws its whole path; the fading tail is a View choice
    window.replay.seek(window.clock.start_s + 10.0)
    from imuscope.core.frames import enu_to_gl

    now = window.clock.position_s
    results = window.loaded.results

    def tail_span():
        """Indices of the first and last sample the trail shows, found by their positions."""
        shown = np.asarray(window.scene.trail.pos)
        gl = enu_to_gl(window.session.replay_pos)
        return [
            int(np.argmin(np.linalg.norm(gl - point, axis=1))) for point in (shown[0], shown[-1])
        ]

    for tail_s in (5.0, 10.0):
        window.set_trail_length(tail_s)
        first, last = tail_span()
        assert results.time_s[last] == pytest.approx(now)
        assert results.time_s[first] == pytest.approx(now - tail_s, abs=0.005)
    assert window.settings.trail_s == 10.0


def test_the_png_exports_are_pictures_of_what_is_on_screen(make_window, qtbot, sim_log, tmp_path):
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([sim_log])
    scene_png = window.exports.export_scene_png(str(tmp_path / "scene.png"))
    plots_png = window.exports.export_plots_png(str(tmp_path / "plots.png"))
    for path, widget in ((scene_png, window.scene_view), (plots_png, window.plots)):
        image = QtGui.QImage(str(path))
        assert not image.isNull(), path
        ratio = widget.devicePixelRatioF()
        assert (image.width(), image.height()) == (
            round(widget.width() * ratio),
            round(widget.height() * ratio),
        )
        colours = {
            image.pixel(x, y)
            for x in range(0, image.width(), 7)
            for y in range(0, image.height(), 7)
        }
        assert len(colours) > 20, f"{path.name} is nearly one colour"
    bad = window.exports.export_scene_png(str(tmp_path / "no-such-folder" / "scene.png"))
    assert bad is None and "Cannot write" in window.banner_text()


@pytest.mark.parametrize(
    "label, title_word",
    [
        ("Gyro calibration…", "Gyro"),
        ("Compass calibration…", "Compass"),
        ("Compass latency…", "latency"),
    ],
)
def test_the_calibration_menu_opens_each_wizard_on_the_live_device(
    make_window, qtbot, label, title_word
):
    window = make_window(device_url=REST_URL)
    action = next(a for a in window.wizard_actions if a.text() == label)
    assert action.isEnabled(), action.toolTip()
    action.trigger()
    dialogs = _open_dialogs()
    assert len(dialogs) == 1, [d.windowTitle() for d in dialogs]
    assert title_word.lower() in dialogs[0].windowTitle().lower()
    assert window.banner.kind != "error" or "wizard" not in window.banner_text()
    dialogs[0].reject()
    qtbot.waitUntil(lambda: not dialogs[0].isVisible(), timeout=5000)


def test_a_recent_file_that_is_gone_says_so_and_leaves_the_recent_list(
    make_window, qtbot, tmp_path, write_sim_log
):
    path = write_sim_log(tmp_path / "short.csv", "rest", 2.0, seed=6)
    window = make_window(device_url=REST_URL)
    window.settings.add_recent_file(path)
    window._fill_recent_menu()
    window.picker.fill()
    path.unlink()  # moved or deleted since
    [action] = window.recent_menu.actions()
    action.trigger()
    assert "no such file" in window.banner_text() and str(path) in window.banner_text()
    assert window.settings.recent_files == [] and not window.recent_menu.isEnabled()
    assert ("log", str(path.resolve())) not in [
        window.device_box.itemData(i) for i in range(window.device_box.count())
    ]
    assert (
        window.device_box.currentData() == ("device", REST_URL) and window.mode == "live"
    )  # still live


def test_a_second_gyro_calibration_on_the_live_device_finds_the_same_offsets_and_puts_them_in_force(
    make_window, qtbot
):
    window = make_window(device_url=REST_URL)
    qtbot.waitUntil(lambda: window.plot_buffer.count > 50, timeout=20000)
    device = window.live.device
    true_bias = np.array(device.info.calibration["simulator"]["errors"]["gyro_bias_dps"])
    action = next(a for a in window.wizard_actions if a.text() == "Gyro calibration…")
    for attempt in ("first", "second"):
        generation = window.live.attach.generation
        action.trigger()
        [wizard] = _open_dialogs()
        wizard.duration_box.setValue(2.0)  # the shortest the box offers
        wizard.start_button.click()
        qtbot.waitUntil(lambda: wizard.state != "capturing", timeout=20000)
        assert wizard.state == "done", wizard.status.text()
        measured = np.array(wizard.result.offsets_dps)
        # measured on raw readings: the second time too, although the first offsets are in force
        # (2 s of 0.095 °/s noise: σ of the mean 0.004 °/s; without the fix the second gives ~0)
        assert np.abs(measured - true_bias).max() < 0.02, attempt
        assert wizard.save()
        wizard.close()
        # saved → in force now, as after a replug: the device's offsets and the live pipeline's profile
        qtbot.waitUntil(
            lambda: np.allclose(device.info.calibration["host"]["gyro_offsets_dps"], measured),
            timeout=5000,
        )
        assert window.live.attach.generation == generation + 1
        assert "saved and in force" in window.statusBar().currentMessage()
        window._update_status()
        assert (
            window.live_view._profile_generation == window.live.attach.generation
        )  # pipeline rebuilt on it
    # the rate the window shows at rest is now centred on zero, not on the ≥ 0.05 °/s bias
    count = window.plot_buffer.count
    qtbot.waitUntil(lambda: window.plot_buffer.count > count + 500, timeout=10000)
    gyro = np.column_stack([window.plot_buffer.column(f"gyro_dps_{a}")[-500:] for a in "xyz"])
    assert np.abs(np.nanmean(gyro, axis=0)).max() < 0.025


def test_a_calibration_saved_while_recording_goes_on_in_a_new_file_that_says_so(
    make_window, qtbot, tmp_path
):
    window = make_window(device_url=REST_URL)
    qtbot.waitUntil(lambda: window.plot_buffer.count > 50, timeout=20000)
    path = window.recording.record_to(tmp_path / "session.csv")
    qtbot.waitUntil(lambda: window.live.recorder.samples_written > 100, timeout=20000)
    action = next(a for a in window.wizard_actions if a.text() == "Gyro calibration…")
    action.trigger()
    [wizard] = _open_dialogs()
    wizard.duration_box.setValue(2.0)
    wizard.start_button.click()
    qtbot.waitUntil(lambda: wizard.state != "capturing", timeout=20000)
    assert wizard.state == "done", wizard.status.text()
    assert wizard.save()
    wizard.close()
    assert "the recording goes on in a new file" in window.statusBar().currentMessage()
    recorder = window.live.recorder
    qtbot.waitUntil(lambda: len(recorder.paths) == 2, timeout=5000)
    window.recording.update_label()
    assert "session-2.csv" in window.recording.record_label.text()  # the file being written now
    count = recorder.samples_written
    qtbot.waitUntil(lambda: recorder.samples_written > count + 100, timeout=20000)
    window.recording.stop_recording()
    assert "and 1 more part(s), to session-2.csv" in window.statusBar().currentMessage()
    first, second = (open_log(p) for p in [path, tmp_path / "session-2.csv"])
    assert first.header["calibration"]["host"]["gyro_offsets_dps"] == [0.0, 0.0, 0.0]
    np.testing.assert_allclose(
        second.header["calibration"]["host"]["gyro_offsets_dps"], wizard.result.offsets_dps
    )
    assert second.header["profile"]["applied_on_device"] == ["gyro offsets"]
    # the second part is centred on zero at rest: its header is true of its samples
    assert np.abs(second.read_all().gyro_dps.mean(axis=0)).max() < 0.03


def test_at_a_slow_data_interval_the_live_plots_still_draw_lines(make_window, qtbot):
    window = make_window(device_url=REST_URL)
    qtbot.waitUntil(lambda: window.plot_buffer.count > 20, timeout=20000)
    window.interval_box.activated.emit(window.interval_box.findData(256.0))
    assert window.live_view.pipeline.interval_s == pytest.approx(
        0.256
    )  # the live pipeline knows the new spacing
    # the rows the live session had processed before the switch are at 4 ms; the next ones at 256 ms
    switched_at = window.live_session.ring.total_rows
    qtbot.waitUntil(lambda: window.live_view._next_seq >= switched_at + 6, timeout=20000)
    times = window.plot_buffer.time()[-5:]
    assert np.diff(times) == pytest.approx([0.256] * 4, abs=1e-6)
    # one event every 256 ms is the stream, not a silence: no gap rows between them
    assert np.isfinite(window.plot_buffer.column("acc_g_z")[-5:]).all()


def test_a_bug_in_an_event_handler_is_shown_in_the_banner(make_window):
    from imuscope.app.commands.gui import error_banner_hook

    window = make_window(start_live=False)
    printed = []
    hook = error_banner_hook(window, previous=lambda *exc: printed.append(exc))
    try:
        raise ZeroDivisionError("division by zero")
    except ZeroDivisionError as exc:
        hook(type(exc), exc, exc.__traceback__)
    assert len(printed) == 1  # still printed as before
    assert (
        window.banner.kind == "error"
        and "ZeroDivisionError: division by zero" in window.banner_text()
    )


def test_a_folder_on_the_command_line_opens_like_a_dropped_one(
    make_window, qtbot, sim_log, tmp_path
):
    import shutil

    folder = tmp_path / "session"
    folder.mkdir()
    shutil.copy(sim_log, folder / "figure8.csv")
    (folder / "notes.md").write_text("# notes\n")
    window = make_window(start_live=False, files=[folder])  # `imuscope session/`
    qtbot.waitUntil(lambda: window.loaded is not None, timeout=60000)
    assert window.loaded.path == folder / "figure8.csv" and window.mode == "replay"
    assert window.banner.kind != "error" or not window.banner.isVisible()


def test_file_open_folder_lists_the_logs_of_the_chosen_folder(
    make_window, qtbot, sim_log, tmp_path, monkeypatch
):
    import shutil

    shutil.copy(sim_log, tmp_path / "a.csv")
    shutil.copy(sim_log, tmp_path / "b.csv")
    window = make_window(start_live=False)
    monkeypatch.setattr(
        QtWidgets.QFileDialog, "getExistingDirectory", lambda *args, **kwargs: str(tmp_path)
    )
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.open_folder_action.trigger()
    assert [
        window.replay.log_choice.itemData(i) for i in range(window.replay.log_choice.count())
    ] == [str(tmp_path / "a.csv"), str(tmp_path / "b.csv")]


def test_a_huge_folder_is_looked_through_only_so_far(sim_log, tmp_path):
    import shutil

    from imuscope.core.logs.folders import logs_in_folder

    for name in ("a.csv", "b.csv", "c.csv"):
        shutil.copy(sim_log, tmp_path / name)
    (tmp_path / "d.txt").write_text("notes\n")
    assert logs_in_folder(tmp_path) == (
        [str(tmp_path / n) for n in ("a.csv", "b.csv", "c.csv")],
        ["d.txt"],
        False,
    )
    logs, skipped, stopped = logs_in_folder(
        tmp_path, max_files=2
    )  # e.g. a home folder dropped by mistake
    assert logs == [str(tmp_path / "a.csv"), str(tmp_path / "b.csv")] and skipped == [] and stopped
    assert logs_in_folder(tmp_path, limit=1)[2]


def test_a_calibration_from_a_loaded_log_goes_into_the_profile_of_the_device_that_recorded_it(
    make_window, qtbot, tmp_path, write_sim_log
):
    from imuscope.core.calibration.profiles import load_profile

    path = write_sim_log(tmp_path / "still.csv", "rest", 12.0, seed=7, serial="301999")
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([path])
    next(a for a in window.wizard_actions if a.text() == "Gyro calibration…").trigger()
    [wizard] = _open_dialogs()
    wizard.start()
    wizard.run_to_end()
    assert wizard.state == "done", wizard.status.text()
    assert wizard.save()
    wizard.close()
    assert load_profile("301999")["gyro_offsets_dps"] == pytest.approx(wizard.result.offsets_dps)
    assert load_profile("simulator")["gyro_offsets_dps"] is None  # not some default name


def test_help_lists_every_keyboard_shortcut_the_window_has(make_window):
    window = make_window(start_live=False)
    dialog = window.show_shortcuts()
    table = dialog.findChild(QtWidgets.QTableWidget)
    listed = {(table.item(r, 0).text(), table.item(r, 1).text()) for r in range(table.rowCount())}
    for key, does in (
        ("Space", "Play/pause"),
        ("M", "Add marker"),
        ("[", "Range start at the cursor"),
        ("]", "Range end at the cursor"),
        ("N", "Next marker"),
        ("Shift+N", "Previous marker"),
        ("Ctrl+O", "Open"),
        ("Esc", "Clear range"),
        ("F1", "Keyboard shortcuts"),
    ):
        assert (key, does) in listed, (key, does)
    # and nothing it lists is made up: each row is an action of the window with that key
    actions = {
        (a.shortcut().toString(QtGui.QKeySequence.SequenceFormat.NativeText), a.text().rstrip("…"))
        for a in window.actions()
    }
    assert listed <= actions
    dialog.close()


def test_no_menu_offers_two_entries_of_the_same_name_and_the_panel_toggles_work(make_window):
    window = make_window(start_live=False)

    def entries(menu):
        return [a.text() for a in menu.actions() if not a.isSeparator()]

    for top in window.menuBar().actions():
        menus = [top.menu()] + [a.menu() for a in top.menu().actions() if a.menu() is not None]
        for menu in menus:
            names = entries(menu)
            assert len(names) == len(set(names)), (menu.title(), names)
    view = next(a.menu() for a in window.menuBar().actions() if a.text() == "&View")
    toggles = {a.text(): a for a in view.actions()}
    assert {"Plots panel", "Replay bar", "Toolbar", "Plots"} <= set(toggles)
    toggles["Plots panel"].trigger()
    assert not window.plots_dock.isVisible()
    toggles["Plots panel"].trigger()
    assert window.plots_dock.isVisible()


def test_space_holds_the_live_display_while_the_data_goes_on(make_window, qtbot, tmp_path):
    window = make_window(device_url=WALK_URL)
    qtbot.waitUntil(lambda: window.plot_buffer.count > 200, timeout=20000)
    path = window.recording.record_to(tmp_path / "during-pause.csv")
    window.play_action.trigger()  # Space
    assert window.live_view.display_paused and "Display paused" in window.banner_text()
    qtbot.wait(150)  # a frame already under way finishes
    held = window.plots.items["acc"].x.copy()
    held_board = np.array(window.scene.board.transform().data())
    held_newest, held_written = (
        float(window.plot_buffer.time()[-1]),
        window.live.recorder.samples_written,
    )
    qtbot.wait(800)
    assert np.array_equal(window.plots.items["acc"].x, held)  # the plot holds still
    assert np.array_equal(
        np.array(window.scene.board.transform().data()), held_board
    )  # and so does the board
    assert window.live.recorder.samples_written > held_written + 100  # the recording goes on
    assert (
        float(window.plot_buffer.time()[-1]) > held_newest + 0.5
    )  # and the fusion, into the buffers
    window.play_action.trigger()
    assert not window.live_view.display_paused and "Display paused" not in window.banner_text()
    qtbot.waitUntil(lambda: not np.array_equal(window.plots.items["acc"].x, held), timeout=5000)
    window.recording.stop_recording()
    assert path.exists()


def test_an_uncalibrated_compass_whose_field_strength_changes_gets_an_offer_to_calibrate(
    make_window, qtbot
):
    window = make_window(
        device_url=WALK_URL
    )  # the simulated unit's hard and soft iron, no calibration yet
    assert "compass" not in (window.live.attach.profile_header or {})
    qtbot.waitUntil(lambda: "field strength changes" in window.banner_text(), timeout=40000)
    assert "no calibration" in window.banner_text()
    window.banner.action_button.click()  # "Calibrate the compass"
    qtbot.waitUntil(lambda: any("ompass" in d.windowTitle() for d in _open_dialogs()), timeout=5000)
    for dialog in _open_dialogs():
        dialog.close()


def test_a_calibrated_compass_gets_no_such_offer(make_window, qtbot):
    from imuscope.core.calibration.profiles import load_profile, save_profile
    from imuscope.core.simulator.errors import ErrorModel, resolve_errors

    units = resolve_errors(ErrorModel(), 4)  # the simulated unit of WALK_URL (seed 4)
    profile = load_profile("SIM-1056")
    profile.set_compass(
        {
            "offset_gauss": units.hard_iron_gauss.tolist(),
            "matrix": np.linalg.inv(units.soft_iron).tolist(),
            "field_gauss": float(np.linalg.norm(units.field_enu_gauss)),
        }
    )
    save_profile(profile)
    window = make_window(device_url=WALK_URL)
    qtbot.waitUntil(
        lambda: window.live.attach.profile_header is not None, timeout=10000
    )  # attached
    header = window.live.attach.profile_header
    assert "compass" in header or "compass correction" in header.get("applied_on_device", ())
    qtbot.waitUntil(
        lambda: (
            window.plot_buffer.count > 0
            and window.plot_buffer.time()[-1] - window.plot_buffer.time()[0] > 9.5
        ),
        timeout=40000,
    )
    qtbot.wait(5500)  # one more advice check
    assert "field strength changes" not in window.banner_text()
    strength = window.plot_buffer.column("mag_norm_gauss")[-2500:]
    strength = strength[np.isfinite(strength)]
    assert (
        np.std(strength) / np.mean(strength) < 0.005
    )  # calibrated: the same |B| in every orientation


def test_top_view_is_a_map_north_up_and_fit_frames_the_whole_trajectory(
    make_window, qtbot, sim_log
):
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([sim_log])
    window.top_view_action.trigger()  # T
    scene = window.scene
    centre = np.array(
        [scene.opts["center"].x(), -scene.opts["center"].z(), scene.opts["center"].y()]
    )  # GL → ENU
    cx, cy = scene.project_enu(centre)
    nx, ny = scene.project_enu(centre + [0.0, 0.5, 0.0])  # half a metre north
    ex, ey = scene.project_enu(centre + [0.5, 0.0, 0.0])  # and east
    assert ny < cy - 20 and abs(nx - cx) < 1.0  # north is up the screen
    assert ex > cx + 20 and abs(ey - cy) < 1.0  # east is to the right
    assert window.follow_action.isChecked()

    window.fit_view_action.trigger()  # F
    assert not window.follow_action.isChecked() and not scene.follow_device
    path = window.session.replay_pos[::25]
    pixels = np.array([scene.project_enu(p) for p in path])
    assert np.all((pixels[:, 0] > 0) & (pixels[:, 0] < scene.width()))
    assert np.all((pixels[:, 1] > 0) & (pixels[:, 1] < scene.height()))
    spread = pixels.max(axis=0) - pixels.min(axis=0)
    assert spread.max() > 0.3 * min(
        scene.width(), scene.height()
    )  # framed, not a dot in the middle
