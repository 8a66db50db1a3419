"""The main window: toolbar, 3D view, plots, replay transport, status bar, settings.

Data flow (never one Qt signal per sample): the device's reader thread fills a ring buffer and
wakes the live session's worker (``imuscope.core.session.live_session``), which runs the live pipeline,
the compared engine, the ground truth and the UDP output and appends the results to a ring of
its own; one display timer (~60 Hz) pulls the result rows new since the last frame, appends them
to the plots' fixed-size buffers, redraws a few plots in turn and moves the 3D scene. A loaded
log is read and processed in a worker thread (progress bar, cancellable); the transport then
moves one time cursor shared by the plots and the 3D view.

Start-up: the window draws its first frame before the device is opened and before the fusion
libraries are imported (:meth:`MainWindow._finish_start`); ``start_finished`` says when that
is done. Speed figures and the cost of each part: ``benchmarks/bench_gui.py``.

The window builds the parts (``window_layout``) and lays them out; it holds no feature's state.
Each part owns its widgets and state and shares one ``Session`` (``imuscope.app.gui.session``): the live
view (``live_view``), the replay (``replay_mode``, ``replay_compare``), recording, markers, the
range, exports, tuning and scores, the plot choice and XY plots, UDP output, the device picker
and tools, drops. This module keeps start-up, the toolbar's engine / ZUPT / interval choices
that both live and replay follow, the per-frame and status ticks, and closing. See docs/window.md.
"""

from __future__ import annotations

import base64
import time

import numpy as np
from pyqtgraph.Qt import QtCore, QtGui, QtWidgets

from imuscope.app.gui import engine_boxes, gui_thread_gc
from imuscope.core.session import backend
from imuscope.app.gui.tuning import ProcessingChange
from imuscope.app.gui.jobs import JobRunner
from imuscope.app.gui.exports import ask_save_path
from imuscope.app.gui.live_gait import LiveGaitPart
from imuscope.app.gui.recording_controls import RecordingPart
from imuscope.app.gui.file_drops import FileDropsPart
from imuscope.app.gui.status_line import FrameStats, pipeline_text, source_texts
from imuscope.app.gui.device_picker import DevicePickerPart, default_device_url, device_label  # noqa: F401
from imuscope.app.gui.shortcuts import show_shortcuts
from imuscope.app.gui.transport import PlaybackClock
from imuscope.app.gui.session import Session
from imuscope.app.gui.udp_output import UdpOutputPart
from imuscope.app.gui import window_layout
from imuscope.app.gui.window_layout import ZUPT_PRESET_LABELS, app_icon
from imuscope.app.settings import Settings, load_settings, save_settings
from imuscope.core import __version__
from imuscope.core.frames import gl_to_enu

__all__ = ["MainWindow", "app_icon", "FIRST_RUN_HINT", "PLOTS_PER_FRAME"]

DISPLAY_INTERVAL_MS = 16  # ~60 frames/s requested; the achieved rate is measured, not assumed
from imuscope.app.gui.plot_timing import PLOTS_PER_FRAME  # noqa: E402  (live plots redrawn per display frame, in turn)

STATUS_INTERVAL_MS = 500
STARTUP_FALLBACK_MS = 1000  # open the device even if the 3D view has not drawn by then
FIRST_RUN_HINT = "No 1056 attached — showing the simulator. Drop a log here to replay it."


def _on_session(name: str) -> property:
    """The window's name for what the session holds (the parts read it there)."""
    return property(
        lambda self: getattr(self.session, name),
        lambda self, value: setattr(self.session, name, value),
    )


class MainWindow(QtWidgets.QMainWindow):
    """imuscope's main window. ``device_url=None`` picks a 1056 or the simulator."""

    start_finished = QtCore.Signal()  # the device / logs asked for at construction are opened

    mode = _on_session("mode")
    live = _on_session("live")
    live_session = _on_session("live_session")
    loaded = _on_session("loaded")
    clock = _on_session("clock")
    jobs = _on_session("jobs")
    plot_buffer = _on_session("plot_buffer")
    _dropped_logs = _on_session("listed_logs")

    def __init__(
        self,
        settings: Settings | None = None,
        device_url: str | None = None,
        files=(),
        start_live: bool = True,
    ):
        super().__init__()
        gui_thread_gc.hold(
            self
        )  # Qt objects must not be freed in the reader thread (see the module)
        self.settings = settings if settings is not None else load_settings()
        self.session = Session(self.settings, None, self.statusBar(), self, PlaybackClock())
        self.session.recent_files_changed.connect(self._fill_recent_menu)
        self.session.settings_saved.connect(self.save_settings)
        if self.settings.zupt_preset not in ZUPT_PRESET_LABELS:
            self.settings.zupt_preset = "auto"
        self.setWindowTitle("imuscope")
        self.setWindowIcon(app_icon())
        self.setObjectName("imuscope-main")
        self.setAcceptDrops(True)
        self.resize(1500, 900)

        self._showing_disconnect = False
        self._profile_generation = 0  # which of the live source's attach profiles the pipeline uses
        self._live_advice_due_s: float | None = (
            None  # monotonic s of the next live foot-preset check
        )
        self.stats = FrameStats()
        self._last_shown_position: float | None = None
        self._pipeline_warned = False
        self._last_y_fit = 0.0
        self._started_on_sim_fallback = False

        window_layout.build_central(self)
        self.session.banner = self.banner
        self.udp_output = UdpOutputPart(self.session, self)
        self.drops = FileDropsPart(
            self.session,
            self,
            lambda path: self.tuning.import_setup(path),
            lambda path: self.device_tools.import_calibration_file(path),
        )
        self.picker = DevicePickerPart(self.session, self)
        self.picker.device_wanted.connect(self.connect_device)
        self.picker.disconnect_wanted.connect(self.disconnect_device)
        self.recording = RecordingPart(self.session, self)
        self.live_gait = LiveGaitPart(self.session, self)
        window_layout.build_docks(self)
        window_layout.build_actions(self)
        window_layout.build_toolbar(self)
        window_layout.build_menus(self)
        window_layout.build_status_bar(self)
        self.jobs = JobRunner(self.banner, self.statusBar(), self)
        self.jobs.progressed.connect(self.replay.on_job_progress)
        self.session.mode_changed.connect(self.enable_replay_bar)
        window_layout.restore_window_state(self)

        self.frame_timer = QtCore.QTimer(self)
        self.frame_timer.setTimerType(QtCore.Qt.TimerType.PreciseTimer)
        self.frame_timer.timeout.connect(self._on_frame)
        self.frame_timer.start(DISPLAY_INTERVAL_MS)
        self.status_timer = QtCore.QTimer(self)
        self.status_timer.timeout.connect(self._update_status)
        self.status_timer.start(STATUS_INTERVAL_MS)

        # The window draws first; the device, the logs and the engine list (which imports the
        # fusion libraries) come right after the first frame, or after STARTUP_FALLBACK_MS if
        # no frame comes (a hidden window).
        self._start_request = ([str(f) for f in files], start_live, device_url)
        self.started_up = False
        QtCore.QTimer.singleShot(STARTUP_FALLBACK_MS, self, self._finish_start)

    def _finish_start(self) -> None:
        if self.started_up:
            return
        self.started_up = True
        files, start_live, device_url = self._start_request
        self._fill_engine_boxes()
        self.picker.fill()
        self.xy.open_remembered_xy_plots(self.settings.xy_plots)
        if files:
            self.open_paths(files)  # `imuscope FILE|FOLDER…`, as if dropped
        elif start_live:
            url, fallback = (device_url, False) if device_url else default_device_url()
            self._started_on_sim_fallback = fallback
            self.connect_device(url)
            if fallback:
                self.banner.show_message(FIRST_RUN_HINT, "info")
        self.start_finished.emit()

    def _fill_engine_boxes(self) -> None:
        engine_boxes.fill(
            self.engine_box,
            self.compare_choice,
            self.replay_compare.add_compare_item,
            self.settings,
        )

    def label_engine_boxes(self) -> None:
        """The engine box's and the compare box's texts again, after parameters were set."""
        engine_boxes.relabel(self.engine_box, self.compare_choice, self.settings.engine_params)

    def _update_pipeline_label(self) -> None:
        if not getattr(self, "started_up", False):
            self.pipeline_label.setText(
                "fusion: starting…"
            )  # importing it waits for the first frame
            return
        compared = self.live_compare.spec() if self.live_compare.comparison is not None else None
        self.pipeline_label.setText(pipeline_text(self.session, compared))

    # ==================================================================================
    # device picker
    # ==================================================================================
    def connect_device(self, url: str) -> bool:
        """Open ``url`` and show it live; a failure is shown in the banner and returns False."""
        self.live_view.disconnect_device()
        self.replay.leave()
        return self.live_view.connect_device(url, float(self.interval_box.currentData()))

    def _on_live_connected(self, url: str) -> None:
        self.compare_choice.setCurrentIndex(0)
        self.zero_gyro_action.setEnabled(self.live.device.info.is_live)
        self.picker.show_device(url)
        self._update_status()

    def _on_live_disconnected(self) -> None:
        self._update_status()

    def disconnect_device(self) -> None:
        self.live_view.disconnect_device()

    def reset_position(self) -> None:
        if self.mode == "live":
            self.live_view.reset_position()
        elif self.mode == "replay" and self.loaded is not None:
            self.replay.reset_position()

    def choose_engine(self, name: str) -> None:
        """Put ``name`` in the engine box and process with it (as choosing it there does)."""
        index = self.engine_box.findData(name)
        if index >= 0:
            self.engine_box.setCurrentIndex(index)
            self._on_engine_chosen(index)

    def _on_processing_changed(self, change: ProcessingChange) -> None:
        """Engine parameters, detector thresholds or a setup were put in force (imuscope.app.gui.tuning)."""
        settings = self.settings
        if (
            change.widgets_from_settings
        ):  # a setup: the toolbar and the ZUPT menu show what it chose
            self.zupt_preset_actions[settings.zupt_preset].setChecked(True)
            self.zupt_action.setChecked(settings.zupt)
            if self.engine_box.findData(settings.engine) >= 0:
                self.engine_box.setCurrentIndex(self.engine_box.findData(settings.engine))
        self.label_engine_boxes()
        if self.mode == "live":
            if change.live_changed:
                self.live_view.restart_pipeline()  # the compared engine starts again with it
                self.markers.mark_live_change(change.live_mark)
            elif change.compared_changed:
                self.live_compare.restart()
        elif self.mode == "replay" and self.loaded is not None:
            if change.replay_compared_changed:
                self.replay.engine_params_changed(main_changed=change.replay_main_changed)
            elif change.replay_main_changed:
                self.replay.reprocess()
        self._update_pipeline_label()

    def _on_engine_chosen(self, index: int) -> None:
        self.settings.engine = self.engine_box.itemData(index)
        if self.mode == "live":
            self.live_view.restart_pipeline()
            self.markers.mark_live_change(
                backend.engine_in_use(self.session.engine_spec(offline=False), offline=False)
            )
        elif self.mode == "replay":
            self.replay.reprocess()

    def _on_zupt_toggled(self, checked: bool) -> None:
        self.settings.zupt = bool(checked)
        if self.mode == "live":
            self.live_view.restart_pipeline()
        elif self.mode == "replay":
            self.replay.reprocess()

    def set_zupt_preset(self, preset: str) -> None:
        """Use the "auto" detector (imuscope.core.motion.auto_choice) or the "hand" or "foot" stationary-detector
        thresholds, live and on the loaded log."""
        if preset not in ZUPT_PRESET_LABELS:
            raise ValueError(f"unknown ZUPT preset {preset!r}")
        self.zupt_preset_actions[preset].setChecked(True)
        if preset == self.settings.zupt_preset:
            return
        self.settings.zupt_preset = preset
        if preset in ("foot", "auto"):
            self.banner.retract("zupt-advice")
        if self.mode == "live":
            self.live_view.restart_pipeline()
        elif self.mode == "replay":
            self.replay.reprocess()
        self._update_pipeline_label()

    def toggle_play(self) -> None:
        """Space: play / pause a replay; live, pause / resume the display."""
        if self.mode == "live":
            self.live_view.pause_display(not self.live_view.display_paused)
        else:
            self.replay.toggle_play()

    def _on_compare_engine(self, index: int) -> None:
        choice = self.compare_choice.itemData(index)
        if (
            self.mode == "live"
        ):  # a second engine on the live samples (imuscope.app.gui.live_compare)
            if not self.live_compare.set_choice(choice):
                self.compare_choice.setCurrentIndex(0)
        elif self.mode == "replay":
            self.replay_compare.choose(choice)

    def enable_replay_bar(self, mode: str) -> None:
        """The Replay bar: all of it on a replay; live only its compare box (a second engine
        beside the first); otherwise none of it."""
        self.transport_dock.setEnabled(mode in ("replay", "live"))
        layout = self.transport.layout()
        for i in range(layout.count()):
            widget = layout.itemAt(i).widget()
            if widget is not None and widget is not self.compare_choice:
                widget.setEnabled(mode == "replay")

    def _on_log_shown(self, loaded) -> None:
        """A log is replayed: the picker, the title and the status line say which."""
        self.picker.show_log(loaded.path)
        self.setWindowTitle(f"imuscope — {loaded.path.name}")
        self._update_status()

    def _on_interval_chosen(self, index: int) -> None:
        interval_ms = float(self.interval_box.itemData(index))
        self.settings.data_interval_ms = interval_ms
        self.live_view.set_data_interval_ms(interval_ms)

    def _on_follow_toggled(self, checked: bool) -> None:
        self.settings.follow_device = bool(checked)
        self.scene.follow_device = bool(checked)

    def _on_plots_chosen(self) -> None:
        if self.mode == "replay":
            self.replay.show_position(force=True)  # the shown plots' readouts and y ranges
            self.range.show_stats()  # a selected range lists the shown plots' channels

    def show_shortcuts(self) -> QtWidgets.QDialog:
        return show_shortcuts(self)

    def fit_trajectory(self) -> None:
        """View → Fit the trajectory: the whole log's path (and a second one shown beside it) on
        a replay, the trail live; following the board stops, or it would pull the view away."""
        if self.mode == "replay" and self.loaded is not None:
            points = self.session.replay_pos
            if self.scene.trail_compare.visible():
                points = np.vstack(
                    [points, gl_to_enu(np.asarray(self.scene.trail_compare.pos, dtype=float))]
                )
        else:
            points = self.live_view.trail_positions()
        if self.scene.fit_view(points) and self.follow_action.isChecked():
            self.follow_action.setChecked(False)
            self._on_follow_toggled(False)

    def _on_values_toggled(self, checked: bool) -> None:
        self.settings.show_values = bool(checked)
        self.plots.set_values_visible(checked)
        if checked and self.mode == "replay":
            self.replay.show_position(force=True)

    def set_plot_window(self, seconds: float) -> None:
        self.settings.plot_window_s = float(seconds)
        if self.mode == "live" and self.live is not None:
            self.live_view.make_buffers(self.live.sample_rate_hz)
            self.plots.set_live_window(seconds)
        elif self.mode == "replay":
            start, _ = self.plots.x_window()
            self.plots.set_x_window(start, start + seconds)

    def set_trail_length(self, seconds: float) -> None:
        self.settings.trail_s = float(seconds)
        if self.mode == "live" and self.live is not None:
            self.live_view.make_buffers(self.live.sample_rate_hz)
        else:
            self.replay.show_position(force=True)

    def _on_replay_tail_toggled(self, checked: bool) -> None:
        self.settings.replay_tail = bool(checked)
        self.replay.show_position(force=True)

    def _fill_recent_menu(self) -> None:
        self.recent_menu.clear()
        for path in self.settings.recent_files:
            action = self.recent_menu.addAction(path)
            action.triggered.connect(lambda checked=False, p=path: self.drops.open_recent(p))
        self.recent_menu.setEnabled(bool(self.settings.recent_files))

    def _about(self) -> None:
        QtWidgets.QMessageBox.about(
            self,
            "About imuscope",
            f"imuscope {__version__}\nPhidgetSpatial 3/3/3 1056 viewer, recorder and replay.",
        )

    # ==================================================================================
    # frames and status
    # ==================================================================================
    def _on_frame(self) -> None:
        if self.mode == "live":
            self.live_view.frame()
        else:
            self.replay.frame()
        # The 3D view redraws only when something changed: set_pose() (every live frame, every
        # replay step) and the camera's mouse handlers ask for it. Idle or paused costs nothing.

    def _on_frame_swapped(self) -> None:
        if not self.started_up:
            QtCore.QTimer.singleShot(0, self, self._finish_start)
        now = time.monotonic()
        self.stats.frame(now)
        arrival = self.live_view.frame_presented()
        if arrival is not None:
            self.stats.delays_s.append(now - arrival)

    def _update_status(self) -> None:
        fps = self.stats.fps()
        self.fps_label.setText(f"{fps:.0f} fps" if fps > 0 else "3D idle")
        self._update_pipeline_label()
        self.udp_output.update_label()
        for label, text in zip(
            (self.device_label, self.rate_label, self.counters_label), source_texts(self.session)
        ):
            label.setText(text)
        if self.mode == "live" and self.live is not None:
            self.recording.update_label()
            self.live_gait.update()
            self.live_view.tick(self.device_label)

    def _save_path(self, title: str, suggestion: str, pattern: str) -> str:
        return ask_save_path(self, title, suggestion, pattern)

    def grab_image(self) -> QtGui.QImage:
        """The whole window as the user sees it. QWidget.grab() cannot see into the 3D view's
        native GL window, so the scene is rendered and drawn over its place."""
        image = self.grab().toImage()
        painter = QtGui.QPainter(image)
        painter.drawImage(
            self.scene_view.mapTo(self, QtCore.QPoint(0, 0)), self.scene.render_image()
        )
        painter.end()
        return image

    def banner_text(self) -> str:
        """The message currently shown above the 3D view ('' when none) — for users and tests."""
        return self.banner.text()

    # ==================================================================================
    # drag and drop, closing
    # ==================================================================================
    def dragEnterEvent(self, event: QtGui.QDragEnterEvent) -> None:
        self.drops.drag_enter(event)

    def dragMoveEvent(self, event: QtGui.QDragMoveEvent) -> None:
        self.drops.drag_move(event)

    def dropEvent(self, event: QtGui.QDropEvent) -> None:
        self.drops.drop(event)

    def open_paths(self, paths) -> None:
        """Files and folders dropped or given on the command line (imuscope.app.gui.file_drops)."""
        self.drops.open_paths(paths)

    def save_settings(self) -> None:
        self.settings.window_geometry_b64 = base64.b64encode(bytes(self.saveGeometry())).decode(
            "ascii"
        )
        self.settings.window_state_b64 = base64.b64encode(bytes(self.saveState())).decode("ascii")
        self.settings.shown_first_run_hint = True
        save_settings(self.settings)

    def shutdown(self) -> None:
        """Stop timers, the device and every worker (idempotent)."""
        self.started_up = True  # a start-up still pending must not open the device now
        self.frame_timer.stop()
        self.status_timer.stop()
        self.replay.cancel_loading()
        self.jobs.shutdown()
        self.disconnect_device()
        self.udp_output.stop()
        gui_thread_gc.release(self)  # the threads are stopped: collection may run anywhere again

    def closeEvent(self, event: QtGui.QCloseEvent) -> None:
        try:
            self.save_settings()
        except OSError as exc:
            print(f"imuscope: could not save settings: {exc}")
        for window in self.xy.xy_plots:
            window.hide()  # with the window, and still remembered (closing one by hand forgets it)
        self.shutdown()
        super().closeEvent(event)
