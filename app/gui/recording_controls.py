"""Recording from the window: the Record button, its file dialog, folder, label and the live buffer.

A part of the window (``imuscope.app.gui.session``); the writing itself is the live source's recorder
(``imuscope.core.session.live_source``, ``imuscope.core.session.recorder``), in its own thread. Record and Record for a set time
are enabled while a device is live. What changes in a recording (started, stopped, a marker
taken) goes out as ``Session.recording_changed``, for the markers part.
"""

from __future__ import annotations

from datetime import datetime
from functools import partial
from pathlib import Path

from pyqtgraph.Qt import QtCore, QtWidgets

from imuscope.app.gui.actions import make_action
from imuscope.core.session.live_source import BUFFER_NAME, automatic_recording_path
from imuscope.app.gui.workers import ExportLogJob
from imuscope.core.errors import ImuscopeError


def record_icon(size: int = 16):
    """A red dot, the usual record symbol."""
    from pyqtgraph.Qt import QtGui

    pixmap = QtGui.QPixmap(size, size)
    pixmap.fill(QtCore.Qt.GlobalColor.transparent)
    painter = QtGui.QPainter(pixmap)
    painter.setRenderHint(QtGui.QPainter.RenderHint.Antialiasing)
    painter.setBrush(QtGui.QColor("#e8514a"))
    painter.setPen(QtCore.Qt.PenStyle.NoPen)
    painter.drawEllipse(2, 2, size - 4, size - 4)
    painter.end()
    return QtGui.QIcon(pixmap)


class RecordingPart(QtCore.QObject):
    """Record / stop, a recording of a set time, the recording folder, the toolbar's label
    (``record_label``) and the status bar's (``recording_label``), saving the live buffer."""

    buffer_saved = QtCore.Signal(
        object
    )  # Path of the live buffer saved as a log, written completely
    recording_finished = QtCore.Signal(
        object
    )  # Path of a recording of a set time, stopped by itself when complete

    def __init__(self, session, parent_widget):
        super().__init__(parent_widget)
        self.session = session
        settings = session.settings
        self.record_action = make_action(
            parent_widget,
            "Record",
            self._on_record_toggled,
            "Ctrl+R",
            checkable=True,
            tip="Record the live stream to a CSV v1 log (asks for the file name)",
        )
        self.record_action.setIcon(record_icon())
        self.timed_record_action = make_action(
            parent_widget,
            "Record for a set time…",
            lambda: self.start_timed_recording(),
            "Ctrl+Alt+R",
            tip="Record exactly so many minutes of samples (a still capture for the noise figures, a trial), "
            "then stop by itself",
        )
        self.save_buffer_action = make_action(
            parent_widget,
            f"Save {BUFFER_NAME}",
            lambda: self.save_live_buffer(),
            "Ctrl+Shift+R",
            tip=f"Forgot to press Record? Write the samples of {BUFFER_NAME}, already received, as a "
            "log into the recording folder; the device stays live",
        )
        self.choose_folder_action = make_action(
            parent_widget, "Recording folder…", self.choose_record_folder
        )
        self.split_on_replug_action = make_action(
            parent_widget,
            "New file after a replug",
            self._set_split_on_replug,
            checkable=True,
            tip="When the 1056 is unplugged and plugged in again while recording, continue in a new "
            "numbered file instead of the same one (the timeline stays monotonic either way)",
        )
        self.split_on_replug_action.setChecked(settings.new_file_after_replug)
        self.record_label = QtWidgets.QLabel("")
        self.record_label.setMinimumWidth(10)
        self.recording_label = QtWidgets.QLabel("not recording")
        session.mode_changed.connect(self._on_mode)
        session.live_marker_added.connect(
            lambda number, time_s: self.update_label()
        )  # its count of markers
        self._on_mode(session.mode)

    def _on_mode(self, mode: str) -> None:
        for action in (self.record_action, self.timed_record_action):
            action.setEnabled(mode == "live")
        if mode != "live":
            self.recording_label.setText("not recording")

    @property
    def _live(self):
        return self.session.live

    def record_folder(self) -> Path:
        settings = self.session.settings
        return (
            Path(settings.record_dir).expanduser()
            if settings.record_dir
            else Path.home() / "imuscope-logs"
        )

    def _set_split_on_replug(self, checked: bool) -> None:
        self.session.settings.new_file_after_replug = bool(checked)

    def choose_record_folder(self) -> None:
        folder = QtWidgets.QFileDialog.getExistingDirectory(
            self.session.dialog_parent, "Folder for recordings", str(self.record_folder())
        )
        if folder:
            self.session.settings.record_dir = folder

    def _on_record_toggled(self, checked: bool) -> None:
        if checked:
            self.start_recording()
        else:
            self.stop_recording()

    def start_recording(self) -> Path | None:
        """The Record button: ask for a file name (prefilled with an automatic one), record."""
        if not self._can_record():
            return None
        path = self._ask_record_path("Record to")
        return self.record_to(path) if path else None

    def _ask_record_path(self, title: str) -> str:
        """The file dialog of a recording, prefilled with an automatic name; "" when cancelled."""
        suggestion = automatic_recording_path(self.record_folder())
        path, _ = QtWidgets.QFileDialog.getSaveFileName(
            self.session.dialog_parent,
            title,
            str(suggestion),
            "CSV v1 log (*.csv);;Compressed CSV v1 log (*.csv.gz)",
        )
        if not path:
            self.record_action.setChecked(False)
        return path

    def start_timed_recording(self) -> Path | None:
        """File → Record for a set time…: ask how long and where, record exactly that much (a
        still capture for the noise figures, a calibration run, a trial), then stop by itself."""
        if not self._can_record():
            return None
        settings = self.session.settings
        minutes, accepted = QtWidgets.QInputDialog.getDouble(
            self.session.dialog_parent,
            "Record for a set time",
            "Minutes of samples to record:",
            settings.timed_record_min,
            0.05,
            24 * 60.0,
            2,
        )
        if not accepted:
            return None
        path = self._ask_record_path(f"Record {minutes:g} min to")
        if not path:
            return None
        settings.timed_record_min = minutes
        return self.record_to(path, seconds=60.0 * minutes)

    def record_to(self, path, seconds: float | None = None) -> Path | None:
        """Record the live stream to ``path`` (no dialog); the folder becomes the default one.
        ``seconds``: that much device time, then the recording stops by itself."""
        if not self._can_record():
            return None
        if self._live.recorder is not None:
            self.stop_recording()
        path = Path(path).expanduser()
        if not path.name.endswith((".csv", ".csv.gz")):
            path = path.with_name(path.name + ".csv")
        try:
            path = self._live.record_to(
                path,
                self.session.recording_header(),
                new_file_on_reconnect=self.session.settings.new_file_after_replug,
                seconds=seconds,
            )
        except (OSError, ImuscopeError) as exc:
            self.record_action.setChecked(False)
            self.session.banner.show_message(f"Cannot start recording: {exc}", "error")
            return None
        self.session.settings.record_dir = str(path.parent)
        self.record_action.setChecked(True)
        self.record_action.setText("Stop recording")
        self.update_label()
        return path

    def _can_record(self) -> bool:
        """A live device to record from; else the button is released and the banner says why."""
        if self._live is not None:
            return True
        self.record_action.setChecked(False)
        self.session.banner.show_message("Connect a device to record.", "warning")
        return False

    def stop_recording(self):
        recorder = self._live.stop_recording() if self._live is not None else None
        self.record_action.setChecked(False)
        self.record_action.setText("Record")
        if recorder is not None:
            if recorder.error:
                self.session.banner.show_message(recorder.error, "error")
            else:
                parts = (
                    f" and {len(recorder.paths) - 1} more part(s), to {recorder.paths[-1].name}"
                    if len(recorder.paths) > 1
                    else ""
                )
                self.session.status.showMessage(f"Saved {recorder.path}{parts}", 5000)
                self.session.add_recent_file(recorder.path)
        self.update_label()
        return recorder

    def save_live_buffer(self, path=None) -> Path | None:
        """File → Save the last 10 minutes (BUFFER_NAME): what the live buffer holds, written in the background
        as the log a recording started then would have made (``buffer_saved`` says when), into
        the recording folder under an automatic name unless ``path`` is given."""
        if not self._can_record():
            return None
        block, header = self._live.buffered_log(self.session.recording_header())
        if len(block) < 2:
            self.session.banner.show_message("Nothing received yet to save.", "warning")
            return None
        began = datetime.fromisoformat(header["recorded_at"]).astimezone()
        path = (
            Path(path)
            if path is not None
            else automatic_recording_path(self.record_folder(), began, "-buffer")
        )
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            self.session.banner.show_message(
                f"Cannot save {BUFFER_NAME}: {path.parent}: {exc.strerror or exc}", "error"
            )
            return None
        self.session.jobs.start(
            ExportLogJob(block, header, path),
            partial(self._on_buffer_saved, seconds=block.duration_s),
            "Cannot save the live buffer",
            announced=True,
            finish_on_close=True,
        )
        self.session.status.showMessage(f"Writing {path.name}…")
        return path

    def _on_buffer_saved(self, job, rows: int, seconds: float) -> None:
        path = job.path
        # a banner, not just the status line: its button replays the clip (ranges, noise, spectrum)
        self.session.banner.show_message(
            f"Saved the last {seconds:.0f} s ({rows:,} samples) to {path}",
            "info",
            topic="buffer-saved",
            action=("Replay it", lambda: self.session.open_requested.emit([str(path)])),
        )
        self.session.add_recent_file(path)
        self.buffer_saved.emit(job.path)

    def _finish_timed_recording(self) -> None:
        """A recording of a set time has all its samples: stop it, and offer to replay it."""
        planned_s = self._live.planned_recording_s
        recorder = self.stop_recording()
        if recorder is None or recorder.error:
            return
        minutes, seconds = divmod(int(round(planned_s)), 60)
        self.session.banner.show_message(
            f"Recorded {minutes:02d}:{seconds:02d} ({recorder.samples_written:,} samples) to {recorder.paths[-1]}",
            "info",
            topic="timed-recording",
            action=("Replay it", lambda: self.session.open_requested.emit([str(recorder.path)])),
        )
        self.recording_finished.emit(recorder.path)

    def update_label(self) -> None:
        """The labels from the recorder (the status timer calls this twice a second)."""
        live = self._live
        if live is not None and live.recording_complete:
            self._finish_timed_recording()
        recorder = self.session.recorder()
        self.session.recording_changed.emit()
        if recorder is None:
            self.record_label.setText("")
            self.recording_label.setText("not recording")
            return
        elapsed = int(recorder.elapsed_s)
        size = recorder.size_on_disk  # what the files take, compressed or not
        size_text = f"{size / 1e6:.1f} MB" if size >= 1e6 else f"{size / 1e3:.0f} kB"
        markers = (
            f"  {recorder.markers_added} marker{'s' * (recorder.markers_added != 1)}"
            if recorder.markers_added
            else ""
        )
        planned = live.planned_recording_s
        of = "" if planned is None else f" / {int(planned) // 60:02d}:{int(planned) % 60:02d}"
        text = f"● {recorder.paths[-1].name}  {elapsed // 60:02d}:{elapsed % 60:02d}{of}  {size_text}{markers}"
        self.record_label.setText(f"<span style='color:#e8514a'>{text}</span>")
        self.recording_label.setText(
            "recording" if recorder.error is None else "recording stopped (error)"
        )
