"""The main window: toolbar, 3D view, plots, replay transport, status bar, settings.

Data flow (never one Qt signal per sample): the device's reader thread fills a ring buffer; a
display timer (~40 Hz) pulls what is new, runs the live pipeline on that block (under a
millisecond for a frame's samples, so it stays on this thread), appends to the plots' fixed-size
buffers, redraws a few plots in turn and moves the 3D scene. A loaded log is read and processed
in a worker thread (progress bar, cancellable); the transport then moves one time cursor shared
by the plots and the 3D view.

Start-up: the window draws its first frame before the device is opened and before the fusion
libraries are imported (:meth:`MainWindow._finish_start`); ``start_finished`` says when that
is done. Speed figures and the cost of each part: ``benchmarks/bench_gui.py``.
"""

from __future__ import annotations

import base64
import collections
import time
from pathlib import Path

import numpy as np
from pyqtgraph.Qt import QtCore, QtGui, QtWidgets

from app.gui import backend
from app.gui.banner import Banner
from app.gui.buffers import RollingColumns
from app.gui.display_frame import display_columns
from app.gui.live_source import LiveSource, automatic_recording_path
from app.gui.plot_table import all_columns
from app.gui.plots import PlotPanel
from app.gui.scene3d import Scene3D, embed_scene
from app.gui.transport import PlaybackClock, TransportBar
from app.gui.workers import ExportResultsJob, LoadedLog, LoadLogJob, ProcessJob
from app.settings import Settings, load_settings, save_settings
from core import __version__
from core.errors import ImuscopeError
from core.samples import SampleBlock
from core.timebase import MAX_GAP_S
from core.zupt import ZuptParams

DISPLAY_INTERVAL_MS = 25  # ~40 frames/s requested; the achieved rate is measured, not assumed
PLOTS_PER_FRAME = 3  # live plots redrawn per display frame, in turn
STATUS_INTERVAL_MS = 500
LIVE_ADVICE_WINDOW_S = 30.0  # live, the foot-preset advice looks at this much of the newest data
LIVE_ADVICE_EVERY_S = 5.0  # … this often, until it has been given once for the device
STARTUP_FALLBACK_MS = 1000  # open the device even if the 3D view has not drawn by then
Y_FIT_INTERVAL_S = 0.5  # how often the plots' y ranges follow the data (a range change redraws axes)
DEFAULT_SIM_URL = "sim://?scenario=mixed&realtime=1"
FIRST_RUN_HINT = "No 1056 attached — showing the simulator. Drop a log here to replay it."
DATA_INTERVALS_MS = (4, 8, 16, 24, 32, 64, 128, 256, 512, 1000)
WINDOW_LENGTHS_S = (5.0, 10.0, 30.0, 60.0, 120.0)
TRAIL_LENGTHS_S = (5.0, 10.0, 30.0, 60.0, 300.0)
ASSETS_DIR = Path(__file__).resolve().parents[2] / "assets"


def default_device_url() -> tuple[str, bool]:
    """(url, is_simulator_fallback): the first attached 1056, else the real-time simulator."""
    try:
        from core.devices import available_devices

        for url, _description in available_devices():
            if url.startswith("usb://"):
                return url, False
    except Exception:  # a broken USB stack must not stop the app from starting on the simulator
        pass
    return DEFAULT_SIM_URL, True


def app_icon() -> QtGui.QIcon:
    icon = QtGui.QIcon()
    for name in ("imuscope.svg", "imuscope-256.png"):
        path = ASSETS_DIR / name
        if path.exists():
            icon.addFile(str(path))
    return icon


def device_label(url: str) -> str:
    """A short name for the device picker: "Simulator: walk (seed=2)" for a sim:// URL."""
    if not url.startswith("sim://"):
        return url
    query = dict(part.split("=", 1) for part in url.split("?", 1)[-1].split("&") if "=" in part)
    scenario = query.pop("scenario", "mixed")
    query.pop("realtime", None)
    extra = ", ".join(f"{key}={value}" for key, value in query.items())
    return f"Simulator: {scenario}" + (f" ({extra})" if extra else "")


def record_icon(size: int = 16) -> QtGui.QIcon:
    """A red dot, the usual record symbol."""
    pixmap = QtGui.QPixmap(size, size)
    pixmap.fill(QtCore.Qt.GlobalColor.transparent)
    painter = QtGui.QPainter(pixmap)
    painter.setRenderHint(QtGui.QPainter.RenderHint.Antialiasing)
    painter.setBrush(QtGui.QColor("#e8514a"))
    painter.setPen(QtCore.Qt.PenStyle.NoPen)
    painter.drawEllipse(2, 2, size - 4, size - 4)
    painter.end()
    return QtGui.QIcon(pixmap)


ZUPT_PRESET_LABELS = {"hand": "Hand-held detector", "foot": "Foot-mounted detector (walking)"}
"""The stationary-detector presets of core.zupt.ZUPT_PRESETS, as the ZUPT menu names them."""


def zupt_text(zupt: bool, preset: str) -> str:
    """Status-bar suffix: nothing for the default (ZUPT on, hand-held)."""
    if not zupt:
        return ", no ZUPT"
    return "" if preset == "hand" else f", ZUPT {preset}"


class FrameStats:
    """Frame times and sample-to-screen delays, for the status bar and the benchmark."""

    def __init__(self):
        self.frame_times = collections.deque(maxlen=600)  # host monotonic s of each swapped frame
        self.delays_s = collections.deque(maxlen=600)
        self.first_frame_at: float | None = None
        self.frames = 0

    def frame(self, now: float) -> None:
        self.frames += 1
        self.frame_times.append(now)
        if self.first_frame_at is None:
            self.first_frame_at = now

    def fps(self, over_s: float = 2.0, now: float | None = None) -> float:
        """3D frames drawn per second over the last ``over_s`` seconds up to now (0 when idle:
        the view only redraws when something changed)."""
        now = time.monotonic() if now is None else now
        recent = [t for t in self.frame_times if t >= now - over_s]
        if len(recent) < 2:
            return 0.0
        return (len(recent) - 1) / max(now - recent[0], 1e-9)


class MainWindow(QtWidgets.QMainWindow):
    """imuscope's main window. ``device_url=None`` picks a 1056 or the simulator."""

    start_finished = QtCore.Signal()  # the device / logs asked for at construction are opened
    log_loaded = QtCore.Signal(object)  # LoadedLog, after processing finished
    load_failed = QtCore.Signal(str)
    results_exported = QtCore.Signal(object)  # Path of a results CSV written completely

    def __init__(self, settings: Settings | None = None, device_url: str | None = None, files=(),
                 start_live: bool = True):
        super().__init__()
        self.settings = settings if settings is not None else load_settings()
        if self.settings.zupt_preset not in ZUPT_PRESET_LABELS:
            self.settings.zupt_preset = "hand"
        self.setWindowTitle("imuscope")
        self.setWindowIcon(app_icon())
        self.setObjectName("imuscope-main")
        self.setAcceptDrops(True)
        self.resize(1500, 900)

        self.live: LiveSource | None = None
        self._showing_disconnect = False
        self._profile_generation = 0  # which of the live source's attach profiles the pipeline uses
        self.pipeline = None
        self._live_advice_due_s: float | None = None  # monotonic s of the next live foot-preset check
        self._live_zupt_params = ZuptParams()  # the detector thresholds the live plots compare with
        self.loaded: LoadedLog | None = None
        self.mode = "idle"  # idle | live | replay
        self.clock = PlaybackClock()
        self.stats = FrameStats()
        self._jobs: list = []
        self._load_job: LoadLogJob | None = None
        self._pending_arrival: float | None = None
        self._last_shown_position: float | None = None
        self._position_origin_enu = np.zeros(3)
        self._last_frame_wall = time.monotonic()
        self._last_live = {"quat": np.array([1.0, 0, 0, 0]), "pos": np.zeros(3), "acc": None, "mag": None, "vel": None}
        self._pipeline_warned = False
        self._last_y_fit = 0.0
        self._unreleased: SampleBlock | None = None  # samples whose live results are not out yet
        self._dropped_logs: list[str] = []
        self._started_on_sim_fallback = False
        self._awaiting_gyro_zero = False  # Zero gyro was pressed; its outcome is not shown yet

        self._build_central()
        self._build_docks()
        self._build_actions()
        self._build_toolbar()
        self._build_menus()
        self._build_status_bar()
        self._make_buffers()
        self._restore_window_state()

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
        self._fill_device_box()
        if files:
            self.open_files(files)
        elif start_live:
            url, fallback = (device_url, False) if device_url else default_device_url()
            self._started_on_sim_fallback = fallback
            self.connect_device(url)
            if fallback:
                self.banner.show_message(FIRST_RUN_HINT, "info")
        self.start_finished.emit()

    def _fill_engine_boxes(self) -> None:
        names = backend.engine_names()
        self.engine_box.clear()
        for name in names:
            self.engine_box.addItem(name, name)
        index = self.engine_box.findData(self.settings.engine)
        if index < 0:
            index = 0
            self.settings.engine = self.engine_box.itemData(0)
        self.engine_box.setCurrentIndex(index)
        self.compare_choice.clear()
        self.compare_choice.addItem("compare: none", "")
        for name in names:
            self.compare_choice.addItem(f"compare: {name}", name)

    # ==================================================================================
    # construction
    # ==================================================================================
    def _build_central(self) -> None:
        container = QtWidgets.QWidget()
        layout = QtWidgets.QVBoxLayout(container)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(0)
        self.banner = Banner()
        self.scene = Scene3D()
        self.scene.follow_device = self.settings.follow_device
        self.scene.frameSwapped.connect(self._on_frame_swapped)
        self.scene.drop_paths.connect(self._open_dropped)
        # The GL scene is a native window inside this container (see scene3d.GLSceneWindow).
        self.scene_view = embed_scene(self.scene, container)
        self.scene_view.setMinimumSize(320, 240)
        self.scene_view.setFocusPolicy(QtCore.Qt.FocusPolicy.ClickFocus)
        layout.addWidget(self.banner)
        layout.addWidget(self.scene_view, 1)
        self.setCentralWidget(container)

    def _build_docks(self) -> None:
        self.plots = PlotPanel()
        self.plots.cursor_dragged.connect(self._on_cursor_dragged)
        self.plots_dock = QtWidgets.QDockWidget("Plots", self)
        self.plots_dock.setObjectName("plots-dock")
        self.plots_dock.setWidget(self.plots)
        self.addDockWidget(QtCore.Qt.DockWidgetArea.RightDockWidgetArea, self.plots_dock)

        self.transport = TransportBar()
        for button in (self.transport.back_button, self.transport.play_button, self.transport.forward_button):
            button.setFocusPolicy(QtCore.Qt.FocusPolicy.NoFocus)
        self.log_choice = QtWidgets.QComboBox(toolTip="Loaded logs (drop more files to add)")
        self.log_choice.setMinimumWidth(160)
        self.log_choice.activated.connect(lambda i: self.open_files([self.log_choice.itemData(i)]))
        self.compare_choice = QtWidgets.QComboBox(toolTip="Show a second engine's trajectory side by side")
        self.compare_choice.addItem("compare: none", "")  # engines are listed by _fill_engine_boxes
        self.compare_choice.activated.connect(self._on_compare_engine)
        self.transport.layout().insertWidget(0, self.log_choice)
        self.transport.layout().addWidget(self.compare_choice)
        self.transport.play_toggled.connect(self.toggle_play)
        self.transport.step_requested.connect(self.step)
        self.transport.seek_requested.connect(self.seek)
        self.transport.speed_changed.connect(self._on_speed)
        self.transport.loop_changed.connect(self._on_loop)
        self.transport.set_speed(self.settings.playback_speed)
        self.transport.loop_box.setChecked(self.settings.loop_playback)
        self.transport_dock = QtWidgets.QDockWidget("Replay", self)
        self.transport_dock.setObjectName("transport-dock")
        self.transport_dock.setWidget(self.transport)
        self.transport_dock.setEnabled(False)
        self.addDockWidget(QtCore.Qt.DockWidgetArea.BottomDockWidgetArea, self.transport_dock)
        self.resizeDocks([self.plots_dock], [820], QtCore.Qt.Orientation.Horizontal)

    def _action(self, text: str, slot=None, shortcut=None, checkable=False, tip=None, icon=None) -> QtGui.QAction:
        action = QtGui.QAction(text, self)
        if icon is not None:
            action.setIcon(self.style().standardIcon(icon))
        if shortcut:
            action.setShortcut(QtGui.QKeySequence(shortcut))
        action.setCheckable(checkable)
        if tip:
            action.setToolTip(tip)
            action.setStatusTip(tip)
        if slot is not None:
            action.triggered.connect(slot)
        self.addAction(action)
        return action

    def _build_actions(self) -> None:
        sp = QtWidgets.QStyle.StandardPixmap
        self.connect_action = self._action("Connect", self._on_connect_toggled, checkable=True,
                                           tip="Connect to / disconnect from the chosen device")
        self.record_action = self._action("Record", self._on_record_toggled, "Ctrl+R", checkable=True,
                                          tip="Record the live stream to a CSV v1 log (asks for the file name)")
        self.record_action.setIcon(record_icon())
        self.zupt_action = self._action("ZUPT", self._on_zupt_toggled, checkable=True,
                                        tip="Zero-velocity updates on/off (the arrow: hand-held or foot-mounted detector)")
        self.zupt_action.setChecked(self.settings.zupt)
        self.zupt_menu = QtWidgets.QMenu("ZUPT detector", self)
        self.zupt_preset_actions = {}
        group = QtGui.QActionGroup(self)
        for preset, label in ZUPT_PRESET_LABELS.items():
            action = self.zupt_menu.addAction(label)
            action.setCheckable(True)
            action.setChecked(preset == self.settings.zupt_preset)
            action.triggered.connect(lambda checked=False, p=preset: self.set_zupt_preset(p))
            group.addAction(action)
            self.zupt_preset_actions[preset] = action
        self.reset_position_action = self._action("Reset position", self.reset_position,
                                                  tip="Put the board back at the origin")
        self.zero_gyro_action = self._action("Zero gyro", self.zero_gyro,
                                             tip="Measure and remove the gyro offsets (keep the board still)")
        self.open_action = self._action("Open…", self.open_dialog, "Ctrl+O", icon=sp.SP_DialogOpenButton)
        self.export_csv_action = self._action("Export results CSV…", lambda: self.export_results_csv())
        self.export_3d_action = self._action("Export 3D view PNG…", lambda: self.export_scene_png())
        self.export_plots_action = self._action("Export plots PNG…", lambda: self.export_plots_png())
        self.quit_action = self._action("Quit", self.close, "Ctrl+Q")
        self.follow_action = self._action("Follow device", self._on_follow_toggled, checkable=True)
        self.follow_action.setChecked(self.settings.follow_device)
        self.reset_view_action = self._action("Reset view", self.scene.reset_view, "Home")
        self.play_action = self._action("Play/pause", self.toggle_play, "Space")
        self.step_back_action = self._action("Step back", lambda: self.step(-1), "Left")
        self.step_forward_action = self._action("Step forward", lambda: self.step(1), "Right")
        for action in (self.export_csv_action,):
            action.setEnabled(False)
        self.wizard_actions = self._wizard_actions()

    def _wizard_actions(self) -> list[QtGui.QAction]:
        """Calibration wizards from app.wizards; disabled (with the reason) when not importable."""
        try:
            import app.wizards as wizards
        except Exception as exc:  # being written by the calibration engineer
            wizards, reason = None, f"calibration wizards unavailable: {exc}"
        actions = []
        for label, name in (("Compass calibration…", "open_compass_wizard"),
                            ("Gyro calibration…", "open_gyro_wizard"),
                            ("Compass latency…", "open_latency_wizard")):
            function = getattr(wizards, name, None) if wizards is not None else None
            action = self._action(label, (lambda checked=False, f=function: self._open_wizard(f)))
            if function is None:
                action.setEnabled(False)
                action.setToolTip(reason if wizards is None else f"{name} is not in app.wizards")
            actions.append(action)
        return actions

    def _build_toolbar(self) -> None:
        bar = QtWidgets.QToolBar("Main", self)
        bar.setObjectName("main-toolbar")
        bar.setMovable(True)
        self.addToolBar(bar)
        self.device_box = QtWidgets.QComboBox(toolTip="Device: attached 1056s, the simulator, recent logs")
        self.device_box.setMinimumWidth(230)
        self.device_box.activated.connect(self._on_device_chosen)  # filled by _finish_start
        bar.addWidget(self.device_box)
        bar.addAction(self.connect_action)
        bar.addSeparator()
        bar.addAction(self.record_action)
        bar.widgetForAction(self.record_action).setToolButtonStyle(
            QtCore.Qt.ToolButtonStyle.ToolButtonTextBesideIcon)
        self.record_label = QtWidgets.QLabel("")
        self.record_label.setMinimumWidth(10)
        bar.addWidget(self.record_label)
        bar.addSeparator()
        bar.addWidget(QtWidgets.QLabel(" Interval "))
        self.interval_box = QtWidgets.QComboBox(toolTip="Data interval (ms between samples delivered)")
        for ms in DATA_INTERVALS_MS:
            self.interval_box.addItem(f"{ms} ms", float(ms))
        self.interval_box.setCurrentIndex(max(0, self.interval_box.findData(float(self.settings.data_interval_ms))))
        self.interval_box.activated.connect(self._on_interval_chosen)
        bar.addWidget(self.interval_box)
        bar.addWidget(QtWidgets.QLabel(" Engine "))
        self.engine_box = QtWidgets.QComboBox(toolTip="Orientation engine")
        self.engine_box.addItem(self.settings.engine, self.settings.engine)  # the full list after start-up
        self.engine_box.activated.connect(self._on_engine_chosen)
        bar.addWidget(self.engine_box)
        bar.addAction(self.zupt_action)
        zupt_button = bar.widgetForAction(self.zupt_action)
        zupt_button.setMenu(self.zupt_menu)
        zupt_button.setPopupMode(QtWidgets.QToolButton.ToolButtonPopupMode.MenuButtonPopup)
        bar.addSeparator()
        bar.addAction(self.reset_position_action)
        bar.addAction(self.zero_gyro_action)
        calibrate = QtWidgets.QToolButton(text="Calibrate", toolTip="Calibration wizards")
        calibrate.setPopupMode(QtWidgets.QToolButton.ToolButtonPopupMode.InstantPopup)
        menu = QtWidgets.QMenu(calibrate)
        for action in self.wizard_actions:
            menu.addAction(action)
        calibrate.setMenu(menu)
        bar.addWidget(calibrate)
        self.main_toolbar = bar

    def _seconds_menu(self, parent_menu, title: str, choices_s, current_s: float, choose) -> None:
        """A submenu of exclusive "N s" choices, the current one checked; ``choose(seconds)`` on pick."""
        menu = parent_menu.addMenu(title)
        group = QtGui.QActionGroup(self)
        for seconds in choices_s:
            action = menu.addAction(f"{seconds:g} s")
            action.setCheckable(True)
            action.setChecked(abs(seconds - current_s) < 1e-9)
            action.triggered.connect(lambda checked=False, s=seconds: choose(s))
            group.addAction(action)

    def _build_menus(self) -> None:
        file_menu = self.menuBar().addMenu("&File")
        file_menu.addAction(self.open_action)
        self.recent_menu = file_menu.addMenu("Recent files")
        self._fill_recent_menu()
        file_menu.addSeparator()
        file_menu.addAction(self.record_action)
        choose_folder = self._action("Recording folder…", self.choose_record_folder)
        file_menu.addAction(choose_folder)
        self.split_on_replug_action = self._action(
            "New file after a replug", self._set_split_on_replug, checkable=True,
            tip="When the 1056 is unplugged and plugged in again while recording, continue in a new "
                "numbered file instead of the same one (the timeline stays monotonic either way)")
        self.split_on_replug_action.setChecked(self.settings.new_file_after_replug)
        file_menu.addAction(self.split_on_replug_action)
        file_menu.addSeparator()
        for action in (self.export_csv_action, self.export_3d_action, self.export_plots_action):
            file_menu.addAction(action)
        file_menu.addSeparator()
        file_menu.addAction(self.quit_action)

        view_menu = self.menuBar().addMenu("&View")
        view_menu.addAction(self.follow_action)
        view_menu.addAction(self.reset_view_action)
        view_menu.addSeparator()
        view_menu.addAction(self.plots_dock.toggleViewAction())
        view_menu.addAction(self.transport_dock.toggleViewAction())
        view_menu.addAction(self.main_toolbar.toggleViewAction())
        self._seconds_menu(view_menu, "Plot window", WINDOW_LENGTHS_S, self.settings.plot_window_s,
                           self.set_plot_window)
        self._seconds_menu(view_menu, "Trajectory tail", TRAIL_LENGTHS_S, self.settings.trail_s,
                           self.set_trail_length)

        replay_menu = self.menuBar().addMenu("&Replay")
        for action in (self.play_action, self.step_back_action, self.step_forward_action):
            replay_menu.addAction(action)
        device_menu = self.menuBar().addMenu("&Device")
        for action in (self.connect_action, self.zupt_action, self.reset_position_action, self.zero_gyro_action):
            device_menu.addAction(action)
        device_menu.addMenu(self.zupt_menu)
        device_menu.addSeparator()
        for action in self.wizard_actions:
            device_menu.addAction(action)
        help_menu = self.menuBar().addMenu("&Help")
        help_menu.addAction(self._action("About imuscope", self._about))

    def _build_status_bar(self) -> None:
        bar = self.statusBar()
        self.device_label = QtWidgets.QLabel("no device")
        self.rate_label = QtWidgets.QLabel("")
        self.counters_label = QtWidgets.QLabel("")
        self.pipeline_label = QtWidgets.QLabel("")
        self.recording_label = QtWidgets.QLabel("not recording")
        self.fps_label = QtWidgets.QLabel("")
        self.progress = QtWidgets.QProgressBar()
        self.progress.setMaximumWidth(220)
        self.progress.setTextVisible(True)
        self.progress.hide()
        self.cancel_button = QtWidgets.QPushButton("Cancel")
        self.cancel_button.clicked.connect(self.cancel_loading)
        self.cancel_button.hide()
        for widget in (self.device_label, self.rate_label, self.counters_label, self.recording_label,
                       self.pipeline_label):
            bar.addWidget(widget)
        bar.addPermanentWidget(self.progress)
        bar.addPermanentWidget(self.cancel_button)
        bar.addPermanentWidget(self.fps_label)
        self._update_pipeline_label()

    def _update_pipeline_label(self) -> None:
        if not getattr(self, "started_up", False):
            self.pipeline_label.setText("fusion: starting…")  # importing it waits for the first frame
            return
        if not backend.pipeline_available():
            text = "fusion: stand-in (tilt+heading, no position)"
        elif self.mode == "live" and not backend.engine_is_causal(self.settings.engine):
            text = f"fusion: {self.settings.engine} needs the whole log; live uses default"
        else:
            text = f"fusion: {self.settings.engine}{zupt_text(self.settings.zupt, self.settings.zupt_preset)}"
        self.pipeline_label.setText(text)

    def _make_buffers(self, rate_hz: float = 250.0) -> None:
        capacity = int(self.settings.plot_window_s * rate_hz * 1.1) + 16
        self.plot_buffer = RollingColumns(capacity, all_columns())
        trail_capacity = int(max(self.settings.trail_s, 1.0) * rate_hz * 1.1) + 16
        self.trail_buffer = RollingColumns(trail_capacity, ("pos_m_x", "pos_m_y", "pos_m_z"))

    def _restore_window_state(self) -> None:
        if self.settings.window_geometry_b64:
            self.restoreGeometry(QtCore.QByteArray(base64.b64decode(self.settings.window_geometry_b64)))
        if self.settings.window_state_b64:
            self.restoreState(QtCore.QByteArray(base64.b64decode(self.settings.window_state_b64)))

    # ==================================================================================
    # device picker
    # ==================================================================================
    def _fill_device_box(self) -> None:
        box = self.device_box
        shown = box.currentData()
        box.clear()
        try:
            from core.devices import available_devices

            devices = available_devices()
        except Exception:
            devices = []
        for url, description in devices:
            if url.startswith("usb://"):
                box.addItem(f"1056 {url[len('usb://'):] or ''} — {description}", ("device", url))
        try:
            from core.simulator import SCENARIOS

            scenarios = list(SCENARIOS)
        except ImportError:
            scenarios = ["mixed"]
        for name in scenarios:
            box.addItem(f"Simulator: {name}", ("device", f"sim://?scenario={name}&realtime=1"))
        for path in self.settings.recent_files:
            box.addItem(f"Log: {Path(path).name}", ("log", path))
        # keep showing what is on screen (a device given by URL is listed again)
        if shown is not None and shown[0] == "device":
            self._select_device_item(shown[1])
        elif shown is not None and self._device_box_index(shown) >= 0:
            box.setCurrentIndex(self._device_box_index(shown))

    def _device_box_index(self, data) -> int:
        """Row of the picker holding ``data`` (("device", url) or ("log", path)), −1 if none."""
        for index in range(self.device_box.count()):
            if tuple(self.device_box.itemData(index) or ()) == tuple(data):
                return index
        return -1

    def _select_device_item(self, url: str) -> None:
        index = self._device_box_index(("device", url))
        if index >= 0:
            self.device_box.setCurrentIndex(index)
            return
        self.device_box.insertItem(0, device_label(url), ("device", url))  # a URL given on the command line
        self.device_box.setCurrentIndex(0)

    def _on_device_chosen(self, index: int) -> None:
        kind, value = self.device_box.itemData(index)
        if kind == "log":
            self.open_files([value])
        else:
            self.connect_device(value)

    def _on_connect_toggled(self, checked: bool) -> None:
        if not checked:
            self.disconnect_device()
            return
        data = self.device_box.currentData()
        if data and data[0] == "device":
            self.connect_device(data[1])
        elif data:
            self.connect_action.setChecked(False)
            self.open_files([data[1]])

    # ==================================================================================
    # live
    # ==================================================================================
    def connect_device(self, url: str) -> bool:
        """Open ``url`` and show it live; a failure is shown in the banner and returns False."""
        self.disconnect_device()
        self._leave_replay()
        try:
            source = LiveSource(url)
            source.set_data_interval_ms(float(self.interval_box.currentData()))
            source.start()
        except (ImuscopeError, OSError, ValueError) as exc:
            self.banner.show_message(f"Cannot open {url}: {exc}", "error")
            self.connect_action.setChecked(False)
            return False
        self.live = source
        self.mode = "live"
        self._showing_disconnect = False
        self._live_advice_due_s = time.monotonic() + LIVE_ADVICE_EVERY_S  # None once given
        self._awaiting_gyro_zero = False
        self._profile_generation = 0
        self.pipeline = self._new_live_pipeline()
        self._make_buffers(1000.0 / max(source.device.info.sample_interval_ms, 1.0))
        self._position_origin_enu = np.zeros(3)
        self.plots.begin_live(self.settings.plot_window_s)
        self.connect_action.setChecked(True)
        self.connect_action.setText("Disconnect")
        self.record_action.setEnabled(True)
        self.zero_gyro_action.setEnabled(source.device.info.is_live)
        self.settings.last_device = url
        self._select_device_item(url)
        if url.startswith("usb://") and self.banner.kind == "info":
            self.banner.hide()
        self._update_status()
        return True

    def disconnect_device(self) -> None:
        if self.live is None:
            return
        if self.record_action.isChecked():
            self.stop_recording()
        live, self.live = self.live, None
        live.close()
        if self.mode == "live":
            self.mode = "idle"
        self.connect_action.setChecked(False)
        self.connect_action.setText("Connect")
        self.record_action.setEnabled(False)
        self._update_status()

    def _zupt_params(self, profile, preset: str):
        """The stationary detector's thresholds for ``profile`` with the ZUPT menu's ``preset``."""
        return ZuptParams.from_profile(backend.zupt_profile(profile, preset))

    def _new_live_pipeline(self):
        self._unreleased = None
        profile = self.live.attach.profile_header if self.live is not None else None
        self._live_zupt_params = ZuptParams()
        try:
            self._live_zupt_params = self._zupt_params(profile, self.settings.zupt_preset)
            return backend.make_live_pipeline(self.settings.engine, self.settings.zupt, profile,
                                              self.settings.zupt_preset)
        except Exception as exc:
            self.banner.show_message(f"Engine {self.settings.engine!r} cannot run live: {exc}; "
                                     "showing tilt and heading only", "warning")
            return backend.TiltHeadingPipeline()

    def _process_live(self, block):
        try:
            return self.pipeline.process(block)
        except Exception as exc:
            if not self._pipeline_warned:
                self._pipeline_warned = True
                self.banner.show_message(f"Fusion pipeline failed ({type(exc).__name__}: {exc}); "
                                         "showing tilt and heading only", "warning")
            self.pipeline = backend.TiltHeadingPipeline()
            return self.pipeline.process(block)

    def _live_frame(self) -> None:
        if self.live is None:
            return
        block = self.live.pull()
        if not len(block):
            return
        results = self._process_live(block)
        # Engines with look-ahead release results later than the samples arrive: show samples
        # together with their results, keeping the rest until their results come.
        if self._unreleased is not None and len(self._unreleased):
            block = SampleBlock.concat([self._unreleased, block])
        released = len(results)
        if released < len(block):
            self._unreleased, block = block.take(slice(released, len(block))), block.take(slice(0, released))
        else:
            self._unreleased = None
        if not len(block):
            return
        columns = display_columns(block, results, self._live_zupt_params)
        pos = np.asarray(results.pos_m, dtype=float) - self._position_origin_enu
        for i, axis in enumerate("xyz"):
            columns[f"pos_m_{axis}"] = pos[:, i]
        self.plot_buffer.append(columns, break_gaps_s=MAX_GAP_S)  # a replug shows as a gap, not a line
        self.trail_buffer.append(columns)
        last = self._last_live
        last["quat"], last["pos"] = results.quat[-1], pos[-1]
        last["vel"] = results.vel_mps[-1]
        if block.acc_valid.any():
            last["acc"] = block.acc_g[np.flatnonzero(block.acc_valid)[-1]]
        if block.mag_valid.any():
            last["mag"] = block.mag_gauss[np.flatnonzero(block.mag_valid)[-1]]

        time_s = self.plot_buffer.time()
        end = float(time_s[-1])
        now = time.monotonic()
        # A few plots per frame, in turn: each frame repaints part of the panel, each plot still
        # scrolls at DISPLAY_RATE / (plots / PLOTS_PER_FRAME) ≈ 13 Hz. A closed or minimised plot
        # dock costs nothing.
        plots_shown = self.plots.isVisible() and not self.isMinimized()
        if plots_shown:
            self.plots.update_live(self.plot_buffer, PLOTS_PER_FRAME)
        if plots_shown and now - self._last_y_fit >= Y_FIT_INTERVAL_S:
            self._last_y_fit = now
            self.plots.fit_y_ranges(time_s, self.plot_buffer.column, end - self.settings.plot_window_s, end)
        self.scene.set_pose(last["quat"], last["pos"])
        self.scene.set_vectors(last["acc"], last["mag"], last["vel"])
        trail = np.column_stack([self.trail_buffer.column(f"pos_m_{a}") for a in "xyz"])
        self.scene.set_trail(self.trail_buffer.time(), trail, self.settings.trail_s, end)
        arrival = self.live.arrivals.arrival_of(float(block.time_s[-1]))
        if arrival is not None and self._pending_arrival is None:
            self._pending_arrival = arrival

    def reset_position(self) -> None:
        if self.mode == "live":
            reset = getattr(self.pipeline, "reset_position", None)
            if callable(reset):
                reset()
                self._position_origin_enu = np.zeros(3)
            else:
                self._position_origin_enu = self._position_origin_enu + np.asarray(self._last_live["pos"])
            self.trail_buffer.clear()
        elif self.mode == "replay" and self.loaded is not None:
            index = self.clock.index()
            self._position_origin_enu = np.asarray(self.loaded.results.pos_m[index], dtype=float)
            self._show_full_log()
            self._show_replay_position(force=True)

    def zero_gyro(self) -> None:
        if self.live is None:
            self.banner.show_message("Zero gyro needs a live device (not a replay).", "warning")
            return
        try:
            self.live.device.zero_gyro()
        except NotImplementedError as exc:
            self.banner.show_message(str(exc), "warning")
            return
        except ImuscopeError as exc:
            self.banner.show_message(f"Zero gyro failed: {exc}", "error")
            return
        self._awaiting_gyro_zero = True
        self.statusBar().showMessage("Zeroing the gyro: keep the board still…")

    def _show_gyro_zero_outcome(self) -> None:
        """Once the device has finished zeroing: the new offsets, or why it refused (it keeps the
        old offsets when the board moved during the 2 s)."""
        status, reason = getattr(self.live.device, "gyro_zero_status", ("done", ""))
        if status == "zeroing":
            return
        self._awaiting_gyro_zero = False
        if status == "refused":
            self.statusBar().clearMessage()
            self.banner.show_message(f"{reason[:1].upper()}{reason[1:]}. Keep the board still and try again.",
                                     "warning", topic="gyro-zero")
            return
        self.banner.retract("gyro-zero")
        offsets = self.live.device.info.calibration.get("host", {}).get("gyro_offsets_dps")
        detail = f": offsets {', '.join(f'{v:+.3f}' for v in offsets)} °/s" if offsets else ""
        self.statusBar().showMessage(f"Gyro zeroed{detail}", 8000)

    # --- recording -------------------------------------------------------------------------
    def record_folder(self) -> Path:
        return Path(self.settings.record_dir).expanduser() if self.settings.record_dir else Path.home() / "imuscope-logs"

    def _set_split_on_replug(self, checked: bool) -> None:
        self.settings.new_file_after_replug = bool(checked)

    def choose_record_folder(self) -> None:
        folder = QtWidgets.QFileDialog.getExistingDirectory(self, "Folder for recordings", str(self.record_folder()))
        if folder:
            self.settings.record_dir = folder

    def _on_record_toggled(self, checked: bool) -> None:
        if checked:
            self.start_recording()
        else:
            self.stop_recording()

    def start_recording(self) -> Path | None:
        """The Record button: ask for a file name (prefilled with an automatic one), record."""
        if self.live is None:
            self.record_action.setChecked(False)
            self.banner.show_message("Connect a device to record.", "warning")
            return None
        suggestion = automatic_recording_path(self.record_folder())
        path, _ = QtWidgets.QFileDialog.getSaveFileName(
            self, "Record to", str(suggestion), "CSV v1 log (*.csv);;Compressed CSV v1 log (*.csv.gz)")
        if not path:
            self.record_action.setChecked(False)
            return None
        return self.record_to(path)

    def record_to(self, path) -> Path | None:
        """Record the live stream to ``path`` (no dialog); the folder becomes the default one."""
        if self.live is None:
            self.record_action.setChecked(False)
            self.banner.show_message("Connect a device to record.", "warning")
            return None
        if self.live.recorder is not None:
            self.stop_recording()
        path = Path(path).expanduser()
        if not path.name.endswith((".csv", ".csv.gz")):
            path = path.with_name(path.name + ".csv")
        try:
            path = self.live.record_to(path, {"app_engine": self.settings.engine, "app_zupt": self.settings.zupt,
                                              "app_zupt_preset": self.settings.zupt_preset},
                                       new_file_on_reconnect=self.settings.new_file_after_replug)
        except (OSError, ImuscopeError) as exc:
            self.record_action.setChecked(False)
            self.banner.show_message(f"Cannot start recording: {exc}", "error")
            return None
        self.settings.record_dir = str(path.parent)
        self.record_action.setChecked(True)
        self.record_action.setText("Stop recording")
        self._update_record_label()
        return path

    def stop_recording(self):
        recorder = self.live.stop_recording() if self.live is not None else None
        self.record_action.setChecked(False)
        self.record_action.setText("Record")
        if recorder is not None:
            if recorder.error:
                self.banner.show_message(recorder.error, "error")
            else:
                self.statusBar().showMessage(f"Saved {recorder.path}", 5000)
                self.settings.add_recent_file(recorder.path)
                self._fill_recent_menu()
        self._update_record_label()
        return recorder

    def _update_record_label(self) -> None:
        recorder = self.live.recorder if self.live is not None else None
        if recorder is None:
            self.record_label.setText("")
            self.recording_label.setText("not recording")
            return
        elapsed = int(recorder.elapsed_s)
        size = recorder.bytes_written
        size_text = f"{size / 1e6:.1f} MB" if size >= 1e6 else f"{size / 1e3:.0f} kB"
        text = f"● {recorder.path.name}  {elapsed // 60:02d}:{elapsed % 60:02d}  {size_text}"
        self.record_label.setText(f"<span style='color:#e8514a'>{text}</span>")
        self.recording_label.setText("recording" if recorder.error is None else "recording stopped (error)")

    # ==================================================================================
    # replay
    # ==================================================================================
    def open_dialog(self) -> None:
        paths, _ = QtWidgets.QFileDialog.getOpenFileNames(
            self, "Open logs", str(Path.home()),
            "Logs (*.csv *.csv.gz *.txt *.mat *.hdf5 *.h5 *.npz);;All files (*)")
        if paths:
            self.open_files(paths)

    def open_files(self, paths) -> None:
        """Load logs (drop, File → Open, recent, command line): the first is shown; all are listed."""
        paths = [str(Path(p).expanduser()) for p in paths if str(p)]
        missing = [p for p in paths if not Path(p).is_file()]
        for path in missing:
            self.banner.show_message(f"Cannot open {path}: no such file", "error")
            if self.settings.forget_recent_file(path):  # moved or deleted: not offered again
                self._fill_recent_menu()
                self._fill_device_box()
        paths = [p for p in paths if p not in missing]
        if not paths:
            return
        for path in paths:
            if path not in self._dropped_logs:
                self._dropped_logs.append(path)
                self.log_choice.addItem(Path(path).name, path)
        self.log_choice.setCurrentIndex(self.log_choice.findData(paths[0]))
        if len(paths) > 1:
            # Each log is processed when it is chosen (processing all at once could take minutes).
            self.statusBar().showMessage(f"{len(paths)} logs listed in the Replay bar; showing "
                                         f"{Path(paths[0]).name} — pick another there to process and show it.", 10000)
        self.load_log(paths[0])

    def _start_job(self, job, role: str, **context):
        job.role = role
        for key, value in context.items():
            setattr(job, key, value)
        job.signals.progress.connect(self._on_job_progress)
        job.signals.finished.connect(self._on_job_finished)
        job.signals.failed.connect(self._on_job_failed)
        self._jobs.append(job)
        job.start()
        return job

    def load_log(self, path: str) -> None:
        self.cancel_loading()
        job = LoadLogJob(path, self.settings.engine, self.settings.zupt, zupt_preset=self.settings.zupt_preset)
        self._load_job = job
        self._show_progress(0.0, f"reading {Path(path).name}")
        self._start_job(job, "load", log_path=path)

    def cancel_loading(self) -> None:
        if self._load_job is not None:
            self._load_job.cancel()
            self._load_job = None
        self._hide_progress()

    def _on_job_progress(self, job, fraction: float, text: str) -> None:
        if job is self._load_job:
            self._show_progress(fraction, text)

    def _on_job_finished(self, job, result) -> None:
        self._forget_job(job)
        if job.role == "load":
            self._on_log_loaded(job, result)
        elif job.role == "reprocess":
            self._on_reprocessed(job, result)
        elif job.role == "compare":
            self._on_compare_done(job, result)
        elif job.role == "export":
            self._on_results_exported(job, result)

    def _on_job_failed(self, job, message: str) -> None:
        self._forget_job(job)
        if job is self._load_job:
            self._load_job = None
            self._hide_progress()
        if job.role == "load":
            path = job.log_path
            index = self.log_choice.findData(path)
            if index >= 0 and (self.loaded is None or str(self.loaded.path) != path):
                self.log_choice.removeItem(index)
                self._dropped_logs.remove(path)
            self.banner.show_message(f"Cannot replay {Path(path).name}: {message}", "error")
            self.load_failed.emit(message)
        elif job.role == "export":
            self.statusBar().clearMessage()
            self.banner.show_message(f"Cannot export the results: {message}", "error")
        else:
            self.banner.show_message(f"Processing failed: {message}", "error")

    def _show_progress(self, fraction: float, text: str) -> None:
        if fraction < 0:
            self.progress.setRange(0, 0)
        else:
            self.progress.setRange(0, 1000)
            self.progress.setValue(int(fraction * 1000))
        self.progress.setFormat(text)
        self.progress.setToolTip(text)
        self.progress.show()
        self.cancel_button.show()

    def _hide_progress(self) -> None:
        self.progress.hide()
        self.cancel_button.hide()

    def _on_log_loaded(self, job, loaded: LoadedLog) -> None:
        if job is not self._load_job:
            return  # superseded or cancelled
        self._load_job = None
        self._hide_progress()
        self.disconnect_device()
        self.loaded = loaded
        self.mode = "replay"
        self._position_origin_enu = np.zeros(3)
        self.settings.add_recent_file(loaded.path)
        self._fill_recent_menu()
        self._fill_device_box()
        index = self._device_box_index(("log", str(loaded.path.resolve())))
        if index >= 0:  # the picker shows what is on screen
            self.device_box.setCurrentIndex(index)
        if self.banner.kind == "info":
            self.banner.hide()
        self._show_zupt_advice()
        self.clock.load(loaded.results.time_s if len(loaded.results) else loaded.block.time_s)
        self.clock.speed = self.settings.playback_speed
        self.clock.loop = self.settings.loop_playback
        self.transport.set_range(self.clock.start_s, self.clock.stop_s)
        self.transport_dock.setEnabled(True)
        self.export_csv_action.setEnabled(True)
        self.scene.set_compare_trail(None)
        self.compare_choice.setCurrentIndex(0)
        self._show_full_log()
        self.plots.show_cursor(True)
        self.plots.set_x_window(self.clock.start_s, min(self.clock.stop_s, self.clock.start_s + self.settings.plot_window_s))
        self._show_replay_position(force=True)
        self.setWindowTitle(f"imuscope — {loaded.path.name}")
        self._update_status()
        self.log_loaded.emit(loaded)

    def _leave_replay(self) -> None:
        if self.mode != "replay":
            return
        self.clock.playing = False
        self.loaded = None
        self.mode = "idle"
        self.transport_dock.setEnabled(False)
        self.export_csv_action.setEnabled(False)
        self.scene.set_compare_trail(None)
        self.setWindowTitle("imuscope")

    def _forget_job(self, job) -> None:
        job.join(2.0)
        if job in self._jobs:
            self._jobs.remove(job)

    def _show_full_log(self) -> None:
        loaded = self.loaded
        self._replay_columns = display_columns(loaded.block, loaded.results,
                                               self._zupt_params(loaded.profile, loaded.zupt_preset))
        pos = np.asarray(loaded.results.pos_m, dtype=float) - self._position_origin_enu
        for i, axis in enumerate("xyz"):
            self._replay_columns[f"pos_m_{axis}"] = pos[:, i]
        self._replay_pos = pos
        self.plots.set_data(loaded.block.time_s, self._replay_columns.__getitem__)
        self._last_shown_position = None

    def _show_replay_position(self, force: bool = False) -> None:
        loaded = self.loaded
        if loaded is None:
            return
        position = self.clock.position_s
        if not force and self._last_shown_position == position:
            return
        self._last_shown_position = position
        index = self.clock.index()
        results, block = loaded.results, loaded.block
        self.scene.set_pose(results.quat[index], self._replay_pos[index])
        acc = block.acc_g[index] if block.acc_valid[index] else None
        valid_mag = np.flatnonzero(block.mag_valid[: index + 1])
        mag = block.mag_gauss[valid_mag[-1]] if len(valid_mag) else None
        self.scene.set_vectors(acc, mag, results.vel_mps[index])
        self.scene.set_trail(results.time_s, self._replay_pos, self.settings.trail_s, position)
        self.plots.set_cursor(position)
        if self.clock.playing or force:
            self.plots.keep_cursor_visible()
            now = time.monotonic()
            if force or now - self._last_y_fit >= Y_FIT_INTERVAL_S:
                self._last_y_fit = now
                start, stop = self.plots.x_window()
                self.plots.fit_y_ranges(block.time_s, self._replay_columns.__getitem__, start, stop)
        self.transport.show_position(position, self.clock.playing)

    def toggle_play(self) -> None:
        if self.mode != "replay":
            return
        if not self.clock.playing and self.clock.position_s >= self.clock.stop_s:
            self.clock.seek(self.clock.start_s)  # play again from the start
        self.clock.playing = not self.clock.playing
        self._last_frame_wall = time.monotonic()
        self._show_replay_position(force=True)

    def step(self, samples: int) -> None:
        if self.mode != "replay":
            return
        self.clock.step(samples)
        self._show_replay_position(force=True)

    def seek(self, time_s: float) -> None:
        if self.mode != "replay":
            return
        self.clock.seek(time_s)
        self._show_replay_position(force=True)

    def _on_cursor_dragged(self, time_s: float) -> None:
        if self.mode != "replay":
            return
        self.clock.seek(time_s)
        self._show_replay_position()

    def _on_speed(self, speed: float) -> None:
        self.clock.speed = speed
        self.settings.playback_speed = speed

    def _on_loop(self, loop: bool) -> None:
        self.clock.loop = loop
        self.settings.loop_playback = loop

    def _reprocess(self) -> None:
        """Engine or ZUPT changed on a loaded log: rerun the pipeline in the background."""
        if self.loaded is None:
            return
        if self._load_job is not None:
            self._load_job.cancel()
        job = ProcessJob(self.loaded.block, self.settings.engine, self.settings.zupt, self.loaded.profile,
                         self.settings.zupt_preset)
        self._load_job = job
        self._show_progress(-1.0, f"processing with {self.settings.engine}")
        self._start_job(job, "reprocess", loaded=self.loaded)

    def _on_reprocessed(self, job, results) -> None:
        if job is not self._load_job or job.loaded is not self.loaded:
            return
        self._load_job = None
        self._hide_progress()
        loaded = self.loaded
        detector_changed = (job.zupt, job.zupt_preset) != (loaded.zupt, loaded.zupt_preset)
        loaded.results, loaded.engine, loaded.zupt, loaded.zupt_preset = results, job.engine, job.zupt, job.zupt_preset
        if detector_changed:
            loaded.compare_results.clear()  # computed with the other detector
            self._on_compare_engine(self.compare_choice.currentIndex())  # recompute the one shown
            self._show_zupt_advice()
        self._show_full_log()
        self._show_replay_position(force=True)
        self._update_status()

    def _on_compare_engine(self, index: int) -> None:
        engine = self.compare_choice.itemData(index)
        if not engine or self.loaded is None:
            self.scene.set_compare_trail(None)
            return
        cached = self.loaded.compare_results.get(engine)
        if cached is not None:
            self.scene.set_compare_trail(np.asarray(cached.pos_m) - self._position_origin_enu)
            return
        self._start_job(ProcessJob(self.loaded.block, engine, self.settings.zupt, self.loaded.profile,
                                   self.settings.zupt_preset), "compare",
                        loaded=self.loaded)

    def _on_compare_done(self, job, results) -> None:
        job.loaded.compare_results[job.engine] = results
        if job.loaded is self.loaded and self.compare_choice.currentData() == job.engine:
            self.scene.set_compare_trail(np.asarray(results.pos_m) - self._position_origin_enu)

    # --- export ----------------------------------------------------------------------------
    def _save_path(self, title: str, suggestion: str, pattern: str) -> str:
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, title, str(Path.home() / suggestion), pattern)
        return path

    def export_results_csv(self, path: str | None = None) -> Path | None:
        """Write the loaded log's results, as shown (engine, ZUPT detector), in the layout
        ``imuscope process`` writes (interfaces.md, with the diagnostics), in the background;
        ``results_exported`` says when the file is complete. Returns the path being written."""
        if self.loaded is None:
            return None
        path = path or self._save_path("Export results", f"{self.loaded.path.stem}-results.csv", "CSV (*.csv)")
        if not path:
            return None
        path = Path(path)
        self._start_job(ExportResultsJob(self.loaded.results, path), "export")
        self.statusBar().showMessage(f"Writing {path.name}…")
        return path

    def _on_results_exported(self, job, rows: int) -> None:
        self.statusBar().showMessage(f"Saved {job.path} ({rows:,} rows)", 5000)
        self.results_exported.emit(job.path)

    def export_scene_png(self, path: str | None = None) -> Path | None:
        path = path or self._save_path("Export 3D view", "imuscope-3d.png", "PNG (*.png)")
        if not path:
            return None
        if not self.scene.render_image().save(path):
            self.banner.show_message(f"Cannot write {path}", "error")
            return None
        return Path(path)

    def grab_image(self) -> QtGui.QImage:
        """The whole window as the user sees it. QWidget.grab() cannot see into the 3D view's
        native GL window, so the scene is rendered and drawn over its place."""
        image = self.grab().toImage()
        painter = QtGui.QPainter(image)
        painter.drawImage(self.scene_view.mapTo(self, QtCore.QPoint(0, 0)), self.scene.render_image())
        painter.end()
        return image

    def export_plots_png(self, path: str | None = None) -> Path | None:
        path = path or self._save_path("Export plots", "imuscope-plots.png", "PNG (*.png)")
        if not path:
            return None
        if not self.plots.grab().save(path):
            self.banner.show_message(f"Cannot write {path}", "error")
            return None
        return Path(path)

    # ==================================================================================
    # settings-driven changes
    # ==================================================================================
    def _on_engine_chosen(self, index: int) -> None:
        self.settings.engine = self.engine_box.itemData(index)
        if self.mode == "live":
            self.pipeline = self._new_live_pipeline()
        elif self.mode == "replay":
            self._reprocess()

    def _on_zupt_toggled(self, checked: bool) -> None:
        self.settings.zupt = bool(checked)
        if self.mode == "live":
            self.pipeline = self._new_live_pipeline()
        elif self.mode == "replay":
            self._reprocess()

    def set_zupt_preset(self, preset: str) -> None:
        """Use the "hand" or "foot" stationary-detector thresholds, live and on the loaded log."""
        if preset not in ZUPT_PRESET_LABELS:
            raise ValueError(f"unknown ZUPT preset {preset!r}")
        self.zupt_preset_actions[preset].setChecked(True)
        if preset == self.settings.zupt_preset:
            return
        self.settings.zupt_preset = preset
        if preset == "foot":
            self.banner.retract("zupt-advice")
        if self.mode == "live":
            self.pipeline = self._new_live_pipeline()
        elif self.mode == "replay":
            self._reprocess()
        self._update_pipeline_label()

    def _check_live_zupt_advice(self) -> None:
        """Live: offer the foot preset (once per device) when the newest data is a foot-mounted
        walk whose stances the detector in use misses."""
        due = self._live_advice_due_s
        if (due is None or time.monotonic() < due or not self.settings.zupt
                or self.settings.zupt_preset == "foot"):
            return
        self._live_advice_due_s = time.monotonic() + LIVE_ADVICE_EVERY_S
        if self.banner.isVisible() and self.banner.kind != "info":
            return  # a warning or an error stays in view
        live = self.live
        advice = backend.foot_preset_advice(live.ring.latest(LIVE_ADVICE_WINDOW_S), live.attach.profile_header)
        if advice:
            self._live_advice_due_s = None
            self._offer_foot_preset(f"{live.device.info.name}: {advice} over the last {LIVE_ADVICE_WINDOW_S:g} s")

    def _show_zupt_advice(self) -> None:
        """Offer the foot preset when the loaded log is a walk whose stances the detector misses."""
        loaded = self.loaded
        wanted = loaded is not None and loaded.zupt and loaded.zupt_preset != "foot"
        advice = loaded.zupt_advice if wanted else None
        if advice:
            self._offer_foot_preset(f"{loaded.path.name}: {advice}")
        else:
            self.banner.retract("zupt-advice")

    def _offer_foot_preset(self, why: str) -> None:
        """The banner that offers the foot-mounted detector, with a button that switches to it."""
        self.banner.show_message(f"{why}. Zero-velocity updates need the foot-mounted detector for it.", "info",
                                 topic="zupt-advice",
                                 action=("Use foot-mounted ZUPT", lambda: self.set_zupt_preset("foot")))

    def _on_interval_chosen(self, index: int) -> None:
        interval_ms = float(self.interval_box.itemData(index))
        self.settings.data_interval_ms = interval_ms
        if self.live is not None:
            try:
                self.live.set_data_interval_ms(interval_ms)
            except (ImuscopeError, ValueError) as exc:
                self.banner.show_message(f"Cannot set the data interval: {exc}", "error")
                return
            # the engines and the stationary detector size their windows from the first interval
            self.pipeline = self._new_live_pipeline()

    def _on_follow_toggled(self, checked: bool) -> None:
        self.settings.follow_device = bool(checked)
        self.scene.follow_device = bool(checked)

    def set_plot_window(self, seconds: float) -> None:
        self.settings.plot_window_s = float(seconds)
        if self.mode == "live" and self.live is not None:
            self._make_buffers(1000.0 / max(self.live.device.info.sample_interval_ms, 1.0))
            self.plots.set_live_window(seconds)
        elif self.mode == "replay":
            start, _ = self.plots.x_window()
            self.plots.set_x_window(start, start + seconds)

    def set_trail_length(self, seconds: float) -> None:
        self.settings.trail_s = float(seconds)
        if self.mode == "live" and self.live is not None:
            self._make_buffers(1000.0 / max(self.live.device.info.sample_interval_ms, 1.0))
        else:
            self._show_replay_position(force=True)

    def _fill_recent_menu(self) -> None:
        self.recent_menu.clear()
        for path in self.settings.recent_files:
            action = self.recent_menu.addAction(path)
            action.triggered.connect(lambda checked=False, p=path: self.open_files([p]))
        self.recent_menu.setEnabled(bool(self.settings.recent_files))

    def _open_wizard(self, function) -> None:
        if function is None:
            return
        source = self.live.ring if self.live is not None else (self.loaded.block if self.loaded else None)
        device = self.live.device if self.live is not None else None
        try:
            function(self, source, device=device)
        except Exception as exc:
            self.banner.show_message(f"Calibration wizard failed: {exc}", "error")

    def _about(self) -> None:
        QtWidgets.QMessageBox.about(self, "About imuscope",
                                    f"imuscope {__version__}\nPhidgetSpatial 3/3/3 1056 viewer, recorder and replay.")

    # ==================================================================================
    # frames and status
    # ==================================================================================
    def _on_frame(self) -> None:
        now = time.monotonic()
        wall_dt = now - self._last_frame_wall
        self._last_frame_wall = now
        if self.mode == "live":
            self._live_frame()
        elif self.mode == "replay" and self.clock.playing:
            self.clock.advance(wall_dt)
            self._show_replay_position()
        # The 3D view redraws only when something changed: set_pose() (every live frame, every
        # replay step) and the camera's mouse handlers ask for it. Idle or paused costs nothing.

    def _on_frame_swapped(self) -> None:
        if not self.started_up:
            QtCore.QTimer.singleShot(0, self, self._finish_start)
        now = time.monotonic()
        self.stats.frame(now)
        if self._pending_arrival is not None:
            self.stats.delays_s.append(now - self._pending_arrival)
            self._pending_arrival = None

    def _update_status(self) -> None:
        fps = self.stats.fps()
        self.fps_label.setText(f"{fps:.0f} fps" if fps > 0 else "3D idle")
        self._update_pipeline_label()
        if self.mode == "live" and self.live is not None:
            info = self.live.device.info
            counters = self.live.device.counters
            self.device_label.setText(f"{info.name} · serial {info.serial or '?'}")
            rate = self.live.update_rate()
            self.rate_label.setText(f"{rate:.0f} / {self.live.nominal_rate_hz:.0f} Hz")
            self.counters_label.setText(f"lost {counters.lost_samples} · late {counters.late_packets}"
                                        f" · bad {counters.bad_packets}")
            self._update_record_label()
            self._follow_attach(self.live)
            self._check_live_zupt_advice()
            if self._awaiting_gyro_zero:
                self._show_gyro_zero_outcome()
            reader = self.live.reader
            if reader.error is not None:
                self.banner.show_message(f"Device stopped: {reader.error}", "error")
                self.disconnect_device()
            elif reader.finished.is_set():
                self.statusBar().showMessage("The device stream ended.", 5000)
                self.disconnect_device()
        elif self.mode == "replay" and self.loaded is not None:
            header = self.loaded.header
            self.device_label.setText(f"replay: {self.loaded.path.name} · "
                                      f"{header.get('device', 'unknown device')} · serial {header.get('serial', '?')}")
            n = len(self.loaded.block)
            self.rate_label.setText(f"{n:,} samples")
            applied = backend.describe_profile(self.loaded.profile)
            self.counters_label.setText(f"engine {self.loaded.engine}{zupt_text(self.loaded.zupt, self.loaded.zupt_preset)}"
                                        f" · calibration: {applied or 'none in the log'}")
            self.recording_label.setText("not recording")
        else:
            self.device_label.setText("no device")
            self.rate_label.setText("")
            self.counters_label.setText("")

    def _follow_attach(self, live) -> None:
        """Show an unplugged device and rebuild the live pipeline once the profile is known."""
        if live.disconnected:
            if not self._showing_disconnect:
                self._showing_disconnect = True
                recording = " Recording continues when it comes back." if live.recorder is not None else ""
                self.banner.show_message(f"{live.device.info.name} disconnected — waiting for it to be "
                                         f"plugged in again.{recording}", "warning")
            self.device_label.setText(f"{live.device.info.name} · serial {live.device.info.serial or '?'}"
                                      " · disconnected")
        elif self._showing_disconnect:
            self._showing_disconnect = False
            self.banner.hide()
            self.statusBar().showMessage("Device reconnected; settings re-applied.", 5000)
        if live.attach.generation != self._profile_generation:
            self._profile_generation = live.attach.generation
            for problem in live.attach.profile_problems:
                self.banner.show_message(problem, "warning")
            self.pipeline = self._new_live_pipeline()

    def banner_text(self) -> str:
        """The message currently shown above the 3D view ('' when none) — for users and tests."""
        return self.banner.text()

    # ==================================================================================
    # drag and drop, closing
    # ==================================================================================
    @staticmethod
    def _local_paths(mime: QtCore.QMimeData) -> list[str]:
        if not mime.hasUrls():
            return []
        return [url.toLocalFile() for url in mime.urls() if url.isLocalFile()]

    def dragEnterEvent(self, event: QtGui.QDragEnterEvent) -> None:
        if self._local_paths(event.mimeData()):
            event.acceptProposedAction()
        else:
            event.ignore()

    def dragMoveEvent(self, event: QtGui.QDragMoveEvent) -> None:
        if self._local_paths(event.mimeData()):
            event.acceptProposedAction()

    def dropEvent(self, event: QtGui.QDropEvent) -> None:
        paths = self._local_paths(event.mimeData())
        if not paths:
            event.ignore()
            return
        event.acceptProposedAction()
        self._open_dropped(paths)

    def _open_dropped(self, paths) -> None:
        """Dropped files and folders (a folder: the files in it)."""
        files = []
        for path in paths:
            folder = Path(path)
            files.extend(sorted(str(p) for p in folder.iterdir() if p.is_file()) if folder.is_dir() else [path])
        self.open_files(files)

    def save_settings(self) -> None:
        self.settings.window_geometry_b64 = base64.b64encode(bytes(self.saveGeometry())).decode("ascii")
        self.settings.window_state_b64 = base64.b64encode(bytes(self.saveState())).decode("ascii")
        self.settings.shown_first_run_hint = True
        save_settings(self.settings)

    def shutdown(self) -> None:
        """Stop timers, the device and every worker (idempotent)."""
        self.started_up = True  # a start-up still pending must not open the device now
        self.frame_timer.stop()
        self.status_timer.stop()
        self.cancel_loading()
        for job in list(self._jobs):
            if job.role != "export":  # an export in progress is finished, not thrown away
                job.cancel()
        for job in list(self._jobs):
            job.join(5.0)
        self._jobs.clear()
        self.disconnect_device()

    def closeEvent(self, event: QtGui.QCloseEvent) -> None:
        try:
            self.save_settings()
        except OSError as exc:
            print(f"imuscope: could not save settings: {exc}")
        self.shutdown()
        super().closeEvent(event)
