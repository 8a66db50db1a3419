"""The one object the window's parts share: what is on screen, the settings, and the news.

Each part of the window (``imuscope.app.gui.parts``: recording, UDP output, exports, plots of one's own,
scores, …) owns its own state and widgets and is given this session. It reads what is on screen
here (``mode``: idle | live | replay, the live source, the loaded log, the replay's clock),
says things through ``banner`` and ``status``, starts background work through ``jobs``, and
learns what happens from the signals. Where one part needs another's service (the range's
results export is the exports part's), it is handed that part when it is built.
"""

from __future__ import annotations

import numpy as np
from pyqtgraph.Qt import QtCore

from imuscope.core.motion.auto_choice import log_engine_spec
from imuscope.core.session import backend


class Session(QtCore.QObject):
    """What the window shows and the settings; the parts subscribe to its signals."""

    open_requested = QtCore.Signal(list)  # paths of logs to replay ("Replay it" buttons)
    recent_files_changed = QtCore.Signal()  # settings.recent_files changed: menus list them again
    recording_changed = QtCore.Signal()  # a recording started, stopped, or took a marker
    live_marker_added = QtCore.Signal(
        int, float
    )  # the recording's marker number, its time on screen (s)
    seek_requested = QtCore.Signal(
        float
    )  # move the replay's cursor to this time (s, the log's clock)
    replay_moved = QtCore.Signal(
        int, bool
    )  # the replay's cursor is at this row; True: it jumped there
    settings_saved = QtCore.Signal()  # something asked for the settings to be written now
    mode_changed = QtCore.Signal(str)  # idle | live | replay
    log_opened = QtCore.Signal(object)  # the LoadedLog now on screen, new (not one processed again)
    results_shown = (
        QtCore.Signal()
    )  # the loaded log's results on screen changed (processed again, a new origin)
    mapping_change_requested = QtCore.Signal(
        str
    )  # path of a CSV read with a column map: the import dialog again

    def __init__(self, settings, banner, status_bar, dialog_parent, clock):
        super().__init__(dialog_parent)
        self.settings = settings
        self.banner = banner  # imuscope.app.gui.banner.Banner: messages above the 3D view
        self.status = status_bar  # the window's QStatusBar: short-lived messages
        self.dialog_parent = dialog_parent  # what dialogs are opened over
        self.clock = clock  # imuscope.app.gui.transport.PlaybackClock: the replay's one time cursor
        self._mode = "idle"
        self.live = None  # imuscope.core.session.live_source.LiveSource while live
        self.live_session = None  # imuscope.core.session.live_session.LiveSession: the live pipeline's worker, while live
        self.udp_streamer = None  # imuscope.core.udp.stream.UdpStreamer while Stream over UDP is on (live: the worker sends)
        self.loaded = None  # imuscope.app.gui.workers.LoadedLog while a log is replayed
        self.jobs = (
            None  # imuscope.app.gui.jobs.JobRunner, set by the window once its status bar exists
        )
        self.replay_pos = (
            None  # (N, 3) m ENU: the loaded log's positions as shown (from the origin chosen)
        )
        self.replay_origin_enu = np.zeros(
            3
        )  # m ENU: where Reset position put the origin on the loaded log
        self.replay_columns: dict = {}  # display-frame column → (N,) values of the loaded log, as shown
        self.listed_logs: list[
            str
        ] = []  # the logs in the Replay bar's list (paths), the shown one first listed
        self.plot_buffer = None  # imuscope.core.session.buffers.RollingColumns: live, the newest plot window's columns
        self.live_kind: str | None = (
            None  # what the live classifier takes the stream for (imuscope.app.gui.live_auto)
        )
        self.column_maps: dict = {}  # path of a CSV in no known format → imuscope.app.gui.file_drops.MappingUsed it is read with

    @property
    def mode(self) -> str:
        """idle | live | replay: what the window shows."""
        return self._mode

    @mode.setter
    def mode(self, mode: str) -> None:
        changed, self._mode = mode != self._mode, mode
        if changed:
            self.mode_changed.emit(mode)

    # --- the processing the settings ask for (every job, the live pipeline, the scores) --------
    def engine_spec(
        self, choice: str | None = None, offline: bool = False, detector: str | None = None
    ) -> str:
        """The spec to run for ``choice`` (default: the engine box's), live (``offline`` False) or
        on a loaded log, with the parameters set for it (backend.engine_spec_for). On a log, the
        engine box's "default" with the Automatic detector is the INS, as ``imuscope process``
        runs a log with no flags; ``detector``: as if the ZUPT menu said that one (a tuning of it)."""
        choice = choice or self.settings.engine
        if (
            offline and backend.pipeline_available()
        ):  # the auto default on a log, as `imuscope process`
            choice = (
                log_engine_spec(choice, detector or self.settings.zupt_preset, self.settings.zupt)
                or choice
            )
        elif not offline and choice == "default" and self.live_ins_chosen():
            choice = "ins"  # live, the stream taken for a walk: the causal INS (imuscope.app.gui.live_auto)
        return backend.engine_spec_for(choice, self.settings.engine_params, offline)

    def log_fallback_spec(self) -> str:
        """On a log, the attitude engine the auto default runs where the INS does not apply, with
        the parameters set for it ("smooth:tauMag=5"; "smooth" when none)."""
        return backend.engine_spec_for("default", self.settings.engine_params, True)

    def live_ins_chosen(self) -> bool:
        """Live, the automatic detector took the stream for a kind the INS suits."""
        from imuscope.core.ins.live import INS_KINDS

        return (
            self.settings.zupt
            and self.settings.zupt_preset == "auto"
            and self.live_kind in INS_KINDS
        )

    def every_engine_spec(self) -> list[str]:
        """Every engine, each with the parameters set for it, as a loaded log runs them (the
        scores, a saved report)."""
        from imuscope.core.fusion import ENGINES

        return [self.engine_spec(name, offline=True) for name in ENGINES]

    def zupt_spec(self) -> str:
        """The detector to run: the ZUPT menu's preset with the thresholds set for it
        ("foot:gyro_threshold_dps=40"), or the preset's name when none is set."""
        return backend.detector_spec_for(self.settings.zupt_preset, self.settings.zupt_params)

    def recording_header(self) -> dict:
        """What a recording's (or the saved live buffer's) header says the app ran."""
        return {
            "app_engine": self.engine_spec(offline=False),
            "app_zupt": self.settings.zupt,
            "app_zupt_preset": self.zupt_spec(),
        }

    def recorder(self):
        """The recorder of the recording in progress (``imuscope.core.session.recorder.Recorder``), or None."""
        return self.live.recorder if self.live is not None else None

    def add_recent_file(self, path) -> None:
        self.settings.add_recent_file(path)
        self.recent_files_changed.emit()
