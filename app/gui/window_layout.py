"""The main window's furniture: central 3D view, docks, actions, toolbar, menus, status bar.

Construction only: functions that build the parts and put their widgets, actions and menus in
``window`` (:class:`imuscope.app.gui.main_window.MainWindow` calls them in order from ``__init__``); what
the controls do lives in the parts (``imuscope.app.gui.session``) and in the window's few handlers.
"""

from __future__ import annotations

import base64
from pathlib import Path

from pyqtgraph.Qt import QtCore, QtGui, QtWidgets

from imuscope.app.gui.live_auto import LiveAutoPart
from imuscope.app.gui.actions import make_action
from imuscope.app.gui.icons import app_icon, line_icon  # noqa: F401  (the window's icon, the trail legend)
from imuscope.app.gui.banner import Banner
from imuscope.app.gui.exports import ExportsPart
from imuscope.app.gui.custom_plots import PlotChoicePart
from imuscope.app.gui.device_tools import DeviceToolsPart
from imuscope.app.gui.engine_scores import ScoresPart
from imuscope.app.gui.tuning import TuningPart
from imuscope.app.gui.live_compare import LiveComparePart
from imuscope.app.gui.live_view import LivePart
from imuscope.app.gui.marker_notes import MarkersPart
from imuscope.app.gui.range_selection import RangePart
from imuscope.app.gui.plots import PlotPanel
from imuscope.app.gui.gl_window import embed_scene
from imuscope.app.gui.scene3d import Scene3D
from imuscope.app.gui.replay_compare import ReplayComparePart
from imuscope.app.gui.replay_mode import ReplayPart
from imuscope.app.gui.xy_plot import XYPlotsPart

DATA_INTERVALS_MS = (4, 8, 16, 24, 32, 64, 128, 256, 512, 1000)
WINDOW_LENGTHS_S = (5.0, 10.0, 30.0, 60.0, 120.0)
TRAIL_LENGTHS_S = (5.0, 10.0, 30.0, 60.0, 300.0)
ASSETS_DIR = Path(__file__).resolve().parents[2] / "assets"

ZUPT_PRESET_LABELS = {
    "auto": "Automatic detector (chosen for each log)",
    "hand": "Hand-held detector",
    "foot": "Foot-mounted detector (walking)",
}
"""The stationary-detector presets of imuscope.core.motion.zupt.ZUPT_PRESETS, as the ZUPT menu names them."""


def build_central(window) -> None:
    container = QtWidgets.QWidget()
    layout = QtWidgets.QVBoxLayout(container)
    layout.setContentsMargins(0, 0, 0, 0)
    layout.setSpacing(0)
    window.banner = Banner()
    window.scene = Scene3D()
    window.scene.follow_device = window.settings.follow_device
    window.scene.frameSwapped.connect(window._on_frame_swapped)
    window.scene.drop_paths.connect(window.open_paths)
    # The GL scene is a native window inside this container (see gl_window.GLSceneWindow).
    window.scene_view = embed_scene(window.scene, container)
    window.scene_view.setMinimumSize(320, 240)
    window.scene_view.setFocusPolicy(QtCore.Qt.FocusPolicy.ClickFocus)
    layout.addWidget(window.banner)
    # Under the 3D view, the selected time range's statistics (shown while a range exists):
    # the plots keep their height and the transport its width.
    window.central_splitter = QtWidgets.QSplitter(QtCore.Qt.Orientation.Vertical)
    window.central_splitter.setChildrenCollapsible(False)
    window.central_splitter.addWidget(window.scene_view)
    layout.addWidget(window.central_splitter, 1)
    window.setCentralWidget(container)


def build_docks(window) -> None:
    window.plots = PlotPanel()
    window.exports = ExportsPart(window.session, window, window.scene, window.plots)
    window.xy = XYPlotsPart(
        window.session, window, window.plots, lambda: window.markers.markers_shown()
    )
    window.plot_choice = PlotChoicePart(window.session, window, window.plots, window.xy.new_xy_plot)
    window.plot_choice.shown_changed.connect(window._on_plots_chosen)
    window.tuning = TuningPart(window.session, window, window.plot_choice, window.xy)
    window.tuning.live_compare_spec = lambda: window.live_compare.spec()
    window.tuning.processing_changed.connect(window._on_processing_changed)
    window.range = RangePart(
        window.session,
        window,
        window.plots,
        window.central_splitter,
        window.exports,
        lambda: window.markers.markers_in_log(),
    )
    window.markers = MarkersPart(window.session, window, window.plots, window.range)
    window.scores = ScoresPart(window.session, window, window.tuning, window.range.range_samples)
    window.scores.engine_wanted.connect(window.choose_engine)
    window.scores.preset_wanted.connect(window.set_zupt_preset)
    window.plots.set_values_visible(window.settings.show_values)
    window.plots_dock = QtWidgets.QDockWidget("Plots", window)
    window.plots_dock.setObjectName("plots-dock")
    window.plots_dock.setWidget(window.plots)
    window.addDockWidget(QtCore.Qt.DockWidgetArea.RightDockWidgetArea, window.plots_dock)

    window.compare_choice = QtWidgets.QComboBox(
        toolTip="Show a second trajectory beside the first: another engine's, the reference, another log's"
    )
    window.compare_choice.addItem("compare: none", "")  # engines are listed by engine_boxes.fill
    # wide enough for "compare: log <a file name>" (longer names are elided in the middle)
    window.compare_choice.setSizeAdjustPolicy(
        QtWidgets.QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon
    )
    window.compare_choice.setMinimumContentsLength(26)
    window.compare_choice.activated.connect(window._on_compare_engine)
    window.replay_compare = ReplayComparePart(
        window.session, window.scene, window.plots, window.compare_choice
    )
    window.replay = ReplayPart(
        window.session, window, window.scene, window.plots, window.replay_compare
    )
    window.replay.about_to_show.connect(lambda loaded: window.live_view.disconnect_device())
    window.replay.log_loaded.connect(window._on_log_shown)
    window.replay.reprocessed.connect(window._update_status)
    window.replay.left.connect(lambda: window.setWindowTitle("imuscope"))
    window.replay.preset_wanted.connect(window.set_zupt_preset)
    window.replay.engine_wanted.connect(window.choose_engine)
    window.replay.zupt_wanted.connect(
        lambda on: window.zupt_action.trigger() if window.zupt_action.isChecked() != on else None
    )
    window.transport = window.replay.transport
    window.transport.layout().addWidget(window.compare_choice)
    window.live_compare = LiveComparePart(window.session, window.scene, window.compare_choice)
    window.live_compare.chosen.connect(lambda: window._update_pipeline_label())
    window.live_view = LivePart(
        window.session, window, window.scene, window.plots, window.live_compare, window.isMinimized
    )
    window.live_view.connected.connect(window._on_live_connected)
    window.live_view.disconnected.connect(window._on_live_disconnected)
    window.live_view.about_to_disconnect.connect(
        lambda: (
            window.recording.stop_recording()
            if window.recording.record_action.isChecked()
            else None
        )
    )
    window.live_view.preset_wanted.connect(window.set_zupt_preset)
    window.live_auto = LiveAutoPart(
        window.session,
        window.scene,
        lambda: (window.live_view.restart_pipeline(), window._update_pipeline_label()),
        lambda: window.live_view.last,
    )
    window.transport_dock = QtWidgets.QDockWidget("Replay", window)
    window.transport_dock.setObjectName("transport-dock")
    window.transport_dock.setWidget(window.transport)
    window.transport_dock.setEnabled(False)
    window.addDockWidget(QtCore.Qt.DockWidgetArea.BottomDockWidgetArea, window.transport_dock)
    window.resizeDocks([window.plots_dock], [820], QtCore.Qt.Orientation.Horizontal)


def build_actions(window) -> None:
    sp = QtWidgets.QStyle.StandardPixmap
    window.connect_action = window.picker.connect_action
    window.zupt_action = make_action(
        window,
        "ZUPT",
        window._on_zupt_toggled,
        checkable=True,
        tip="Zero-velocity updates on/off (the arrow: automatic, hand-held or foot-mounted detector)",
    )
    window.zupt_action.setChecked(window.settings.zupt)
    window.zupt_menu = QtWidgets.QMenu("ZUPT detector", window)
    window.zupt_preset_actions = {}
    group = QtGui.QActionGroup(window)
    for preset, label in ZUPT_PRESET_LABELS.items():
        action = window.zupt_menu.addAction(label)
        action.setCheckable(True)
        action.setChecked(preset == window.settings.zupt_preset)
        action.triggered.connect(lambda checked=False, p=preset: window.set_zupt_preset(p))
        group.addAction(action)
        window.zupt_preset_actions[preset] = action
    window.zupt_menu.addSeparator()
    window.zupt_menu.addAction(window.tuning.detector_action)
    window.reset_position_action = make_action(
        window, "Reset position", window.reset_position, tip="Put the board back at the origin"
    )
    window.zero_gyro_action = make_action(
        window,
        "Zero gyro",
        lambda: window.live_view.zero_gyro(),
        tip="Measure and remove the gyro offsets (keep the board still)",
    )
    window.open_action = make_action(
        window, "Open…", lambda: window.drops.open_dialog(), "Ctrl+O", icon=sp.SP_DialogOpenButton
    )
    window.open_folder_action = make_action(
        window,
        "Open folder…",
        lambda: window.drops.open_folder_dialog(),
        "Ctrl+Shift+O",
        tip="List every log in a folder (subfolders too) and show the first",
    )
    window.quit_action = make_action(window, "Quit", window.close, "Ctrl+Q")
    window.follow_action = make_action(
        window, "Follow device", window._on_follow_toggled, checkable=True
    )
    window.follow_action.setChecked(window.settings.follow_device)
    window.reset_view_action = make_action(window, "Reset view", window.scene.reset_view, "Home")
    window.top_view_action = make_action(
        window,
        "Top view",
        window.scene.top_view,
        "T",
        tip="Look straight down: a map of the trajectory, north up",
    )
    window.fit_view_action = make_action(
        window,
        "Fit the trajectory",
        window.fit_trajectory,
        "F",
        tip="Frame the whole trajectory (stops following the board)",
    )
    window.values_action = make_action(
        window,
        "Values in the plots",
        window._on_values_toggled,
        checkable=True,
        tip="Each plot reads out its values at the cursor (live: the newest sample)",
    )
    window.values_action.setChecked(window.settings.show_values)
    window.play_action = make_action(
        window,
        "Play/pause",
        window.toggle_play,
        "Space",
        tip="Play / pause the replay; live, hold the display still (the data goes on)",
    )
    window.step_back_action = make_action(
        window, "Step back", lambda: window.replay.step(-1), "Left"
    )
    window.step_forward_action = make_action(
        window, "Step forward", lambda: window.replay.step(1), "Right"
    )
    window.device_tools = DeviceToolsPart(
        window.session, window, window.live_view, window.live_compare
    )
    window.wizard_actions = window.device_tools.wizard_actions
    window.live_view.advice.compass_wizard = next(
        a for a in window.wizard_actions if a.text().startswith("Compass")
    ).trigger


def build_toolbar(window) -> None:
    bar = QtWidgets.QToolBar("Main", window)
    bar.setObjectName("main-toolbar")
    bar.setMovable(True)
    window.addToolBar(bar)
    window.device_box = window.picker.device_box
    bar.addWidget(window.device_box)
    bar.addAction(window.connect_action)
    bar.addSeparator()
    bar.addAction(window.recording.record_action)
    bar.widgetForAction(window.recording.record_action).setToolButtonStyle(
        QtCore.Qt.ToolButtonStyle.ToolButtonTextBesideIcon
    )
    bar.addWidget(window.recording.record_label)
    bar.addSeparator()
    bar.addWidget(QtWidgets.QLabel(" Interval "))
    window.interval_box = QtWidgets.QComboBox(
        toolTip="Data interval (ms between samples delivered)"
    )
    for ms in DATA_INTERVALS_MS:
        window.interval_box.addItem(f"{ms} ms", float(ms))
    window.interval_box.setCurrentIndex(
        max(0, window.interval_box.findData(float(window.settings.data_interval_ms)))
    )
    window.interval_box.activated.connect(window._on_interval_chosen)
    bar.addWidget(window.interval_box)
    bar.addWidget(QtWidgets.QLabel(" Engine "))
    window.engine_box = QtWidgets.QComboBox(toolTip="Orientation engine")
    # filled after start-up: grow to the longest name then ("default (… live, … on logs)")
    window.engine_box.setSizeAdjustPolicy(QtWidgets.QComboBox.SizeAdjustPolicy.AdjustToContents)
    window.engine_box.addItem(
        window.settings.engine, window.settings.engine
    )  # the full list after start-up
    window.engine_box.activated.connect(window._on_engine_chosen)
    bar.addWidget(window.engine_box)
    tune = QtWidgets.QToolButton(text="…", toolTip="Engine parameters (Ctrl+E)")
    tune.clicked.connect(window.tuning.engine_params_action.trigger)
    bar.addWidget(tune)
    bar.addAction(window.zupt_action)
    zupt_button = bar.widgetForAction(window.zupt_action)
    zupt_button.setMenu(window.zupt_menu)
    zupt_button.setPopupMode(QtWidgets.QToolButton.ToolButtonPopupMode.MenuButtonPopup)
    bar.addSeparator()
    bar.addAction(window.reset_position_action)
    bar.addAction(window.zero_gyro_action)
    calibrate = QtWidgets.QToolButton(text="Calibrate", toolTip="Calibration wizards")
    calibrate.setPopupMode(QtWidgets.QToolButton.ToolButtonPopupMode.InstantPopup)
    menu = QtWidgets.QMenu(calibrate)
    for action in window.wizard_actions:
        menu.addAction(action)
    calibrate.setMenu(menu)
    bar.addWidget(calibrate)
    window.main_toolbar = bar


def seconds_menu(window, parent_menu, title: str, choices_s, current_s: float, choose) -> None:
    """A submenu of exclusive "N s" choices, the current one checked; ``choose(seconds)`` on pick."""
    menu = parent_menu.addMenu(title)
    group = QtGui.QActionGroup(window)
    for seconds in choices_s:
        action = menu.addAction(f"{seconds:g} s")
        action.setCheckable(True)
        action.setChecked(abs(seconds - current_s) < 1e-9)
        action.triggered.connect(lambda checked=False, s=seconds: choose(s))
        group.addAction(action)


def build_menus(window) -> None:
    file_menu = window.menuBar().addMenu("&File")
    file_menu.addAction(window.open_action)
    file_menu.addAction(window.open_folder_action)
    window.recent_menu = file_menu.addMenu("Recent files")
    window._fill_recent_menu()
    file_menu.addSeparator()
    recording = window.recording
    for action in (
        recording.record_action,
        recording.timed_record_action,
        recording.save_buffer_action,
        window.markers.marker_action,
        window.markers.marker_note_action,
        recording.choose_folder_action,
        recording.split_on_replug_action,
    ):
        file_menu.addAction(action)
    file_menu.addSeparator()
    exports = window.exports
    for action in (
        exports.export_csv_action,
        window.range.export_range_action,
        exports.report_action,
        exports.export_3d_action,
        exports.export_plots_action,
    ):
        file_menu.addAction(action)
    file_menu.addSeparator()
    file_menu.addAction(window.tuning.export_setup_action)
    file_menu.addAction(window.tuning.import_setup_action)
    file_menu.addSeparator()
    file_menu.addAction(window.quit_action)

    view_menu = window.menuBar().addMenu("&View")
    view_menu.addAction(window.follow_action)
    view_menu.addAction(window.reset_view_action)
    view_menu.addAction(window.top_view_action)
    view_menu.addAction(window.fit_view_action)
    view_menu.addAction(window.values_action)
    view_menu.addSeparator()
    view_menu.addMenu(window.plot_choice.menu)
    seconds_menu(
        window,
        view_menu,
        "Plot window",
        WINDOW_LENGTHS_S,
        window.settings.plot_window_s,
        window.set_plot_window,
    )
    seconds_menu(
        window,
        view_menu,
        "Trajectory tail",
        TRAIL_LENGTHS_S,
        window.settings.trail_s,
        window.set_trail_length,
    )
    window.replay_tail_action = make_action(
        window,
        "Fading tail on a replay",
        window._on_replay_tail_toggled,
        checkable=True,
        tip="A replay draws only the last seconds of its path, fading (as live); off: the whole path, "
        "the board where the cursor is",
    )
    window.replay_tail_action.setChecked(window.settings.replay_tail)
    view_menu.addAction(window.replay_tail_action)
    view_menu.addSeparator()
    # the docks' and the toolbar's own show/hide actions, named for what they show
    for widget, label in (
        (window.plots_dock, "Plots panel"),
        (window.transport_dock, "Replay bar"),
        (window.main_toolbar, "Toolbar"),
    ):
        toggle = widget.toggleViewAction()
        toggle.setText(label)
        view_menu.addAction(toggle)

    replay_menu = window.menuBar().addMenu("&Replay")
    for action in (window.play_action, window.step_back_action, window.step_forward_action):
        replay_menu.addAction(action)
    for action in (
        window.markers.next_marker_action,
        window.markers.previous_marker_action,
        window.markers.markers_action,
    ):
        replay_menu.addAction(action)
    replay_menu.addSeparator()
    range_actions = window.range.actions
    for action in (*range_actions[:3], window.markers.between_markers_action, *range_actions[3:]):
        replay_menu.addAction(action)
    replay_menu.addSeparator()
    for action in window.scores.actions:
        replay_menu.addAction(action)
    device_menu = window.menuBar().addMenu("&Device")
    for action in (
        window.connect_action,
        window.zupt_action,
        window.reset_position_action,
        window.zero_gyro_action,
    ):
        device_menu.addAction(action)
    device_menu.addMenu(window.zupt_menu)
    device_menu.addAction(window.tuning.engine_params_action)
    device_menu.addAction(window.device_tools.information_action)
    device_menu.addAction(window.device_tools.profile_action)
    device_menu.addAction(window.udp_output.action)
    device_menu.addSeparator()
    for action in window.wizard_actions:
        device_menu.addAction(action)
    help_menu = window.menuBar().addMenu("&Help")
    help_menu.addAction(make_action(window, "Keyboard shortcuts", window.show_shortcuts, "F1"))
    help_menu.addAction(make_action(window, "About imuscope", window._about))


def build_status_bar(window) -> None:
    bar = window.statusBar()
    window.device_label = QtWidgets.QLabel("no device")
    window.rate_label = QtWidgets.QLabel("")
    window.counters_label = QtWidgets.QLabel("")
    window.pipeline_label = QtWidgets.QLabel("")
    window.fps_label = QtWidgets.QLabel("")
    for widget in (
        window.device_label,
        window.rate_label,
        window.counters_label,
        window.recording.recording_label,
        window.pipeline_label,
        window.live_gait.label,
        window.udp_output.label,
    ):
        bar.addWidget(widget)
    bar.addPermanentWidget(window.replay.progress)
    bar.addPermanentWidget(window.replay.cancel_button)
    bar.addPermanentWidget(window.fps_label)
    window._update_pipeline_label()


def restore_window_state(window) -> None:
    if window.settings.window_geometry_b64:
        window.restoreGeometry(
            QtCore.QByteArray(base64.b64decode(window.settings.window_geometry_b64))
        )
    if window.settings.window_state_b64:
        window.restoreState(QtCore.QByteArray(base64.b64decode(window.settings.window_state_b64)))
