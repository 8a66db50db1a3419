"""Recording from the main window: the Record button, its file dialog, folder and status.

A mixin of :class:`app.gui.main_window.MainWindow`; the writing itself is the live source's
recorder (``app.gui.live_source``, ``core.recorder``), in its own thread.
"""

from __future__ import annotations

from datetime import datetime
from pathlib import Path

from pyqtgraph.Qt import QtWidgets

from app.gui.live_source import BUFFER_NAME, automatic_recording_path
from app.gui.workers import ExportLogJob
from core.errors import ImuscopeError


class RecordingControls:
    """Record / stop, the recording folder and the toolbar's recording label (mixin)."""

    def current_recorder(self):
        """The recorder of the recording in progress (``core.recorder.Recorder``), or None."""
        return self.live.recorder if self.live is not None else None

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
        if not self._can_record():
            return None
        path = self._ask_record_path("Record to")
        return self.record_to(path) if path else None

    def _ask_record_path(self, title: str) -> str:
        """The file dialog of a recording, prefilled with an automatic name; "" when cancelled."""
        suggestion = automatic_recording_path(self.record_folder())
        path, _ = QtWidgets.QFileDialog.getSaveFileName(
            self, title, str(suggestion), "CSV v1 log (*.csv);;Compressed CSV v1 log (*.csv.gz)")
        if not path:
            self.record_action.setChecked(False)
        return path

    def start_timed_recording(self) -> Path | None:
        """File → Record for a set time…: ask how long and where, record exactly that much (a
        still capture for the noise figures, a calibration run, a trial), then stop by itself."""
        if not self._can_record():
            return None
        minutes, accepted = QtWidgets.QInputDialog.getDouble(
            self, "Record for a set time", "Minutes of samples to record:", self.settings.timed_record_min,
            0.05, 24 * 60.0, 2)
        if not accepted:
            return None
        path = self._ask_record_path(f"Record {minutes:g} min to")
        if not path:
            return None
        self.settings.timed_record_min = minutes
        return self.record_to(path, seconds=60.0 * minutes)

    def record_to(self, path, seconds: float | None = None) -> Path | None:
        """Record the live stream to ``path`` (no dialog); the folder becomes the default one.
        ``seconds``: that much device time, then the recording stops by itself."""
        if not self._can_record():
            return None
        if self.live.recorder is not None:
            self.stop_recording()
        path = Path(path).expanduser()
        if not path.name.endswith((".csv", ".csv.gz")):
            path = path.with_name(path.name + ".csv")
        try:
            path = self.live.record_to(path, {"app_engine": self.engine_spec(offline=False), "app_zupt": self.settings.zupt,
                                              "app_zupt_preset": self.zupt_spec()},
                                       new_file_on_reconnect=self.settings.new_file_after_replug, seconds=seconds)
        except (OSError, ImuscopeError) as exc:
            self.record_action.setChecked(False)
            self.banner.show_message(f"Cannot start recording: {exc}", "error")
            return None
        self.settings.record_dir = str(path.parent)
        self.record_action.setChecked(True)
        self.record_action.setText("Stop recording")
        self._update_record_label()
        return path

    def _can_record(self) -> bool:
        """A live device to record from; else the button is released and the banner says why."""
        if self.live is not None:
            return True
        self.record_action.setChecked(False)
        self.banner.show_message("Connect a device to record.", "warning")
        return False

    def stop_recording(self):
        recorder = self.live.stop_recording() if self.live is not None else None
        self.record_action.setChecked(False)
        self.record_action.setText("Record")
        if recorder is not None:
            if recorder.error:
                self.banner.show_message(recorder.error, "error")
            else:
                parts = f" and {len(recorder.paths) - 1} more part(s), to {recorder.paths[-1].name}" if len(recorder.paths) > 1 else ""
                self.statusBar().showMessage(f"Saved {recorder.path}{parts}", 5000)
                self.settings.add_recent_file(recorder.path)
                self._fill_recent_menu()
        self._update_record_label()
        return recorder

    def save_live_buffer(self, path=None) -> Path | None:
        """File → Save the last 10 minutes (BUFFER_NAME): what the live buffer holds, written in the background
        as the log a recording started then would have made (``buffer_saved`` says when), into
        the recording folder under an automatic name unless ``path`` is given."""
        if not self._can_record():
            return None
        block, header = self.live.buffered_log({"app_engine": self.engine_spec(offline=False), "app_zupt": self.settings.zupt,
                                                "app_zupt_preset": self.zupt_spec()})
        if len(block) < 2:
            self.banner.show_message("Nothing received yet to save.", "warning")
            return None
        began = datetime.fromisoformat(header["recorded_at"]).astimezone()
        path = Path(path) if path is not None else automatic_recording_path(self.record_folder(), began, "-buffer")
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            self.banner.show_message(f"Cannot save {BUFFER_NAME}: {path.parent}: {exc.strerror or exc}", "error")
            return None
        self._start_job(ExportLogJob(block, header, path), "save-buffer", seconds=block.duration_s)
        self.statusBar().showMessage(f"Writing {path.name}…")
        return path

    def _on_buffer_saved(self, job, rows: int) -> None:
        path = job.path
        # a banner, not just the status line: its button replays the clip (ranges, noise, spectrum)
        self.banner.show_message(f"Saved the last {job.seconds:.0f} s ({rows:,} samples) to {path}", "info",
                                 topic="buffer-saved", action=("Replay it", lambda: self.open_files([str(path)])))
        self.settings.add_recent_file(path)
        self._fill_recent_menu()
        self.buffer_saved.emit(job.path)

    def add_marker(self) -> int | None:
        """File → Add marker (M): mark the moment in the recording, or on a replay add a marker at
        the cursor (``app.gui.marker_notes``); its number, or None."""
        if self.mode == "replay":
            marker = self.add_replay_marker()
            return None if marker is None else marker.number
        number = self.live.add_marker() if self.live is not None else None
        if number is None:
            self.statusBar().showMessage("Markers go into a recording: press Record first", 4000)
        else:
            self.statusBar().showMessage(f"Marker {number} set", 3000)
            self._update_record_label()
            # shown live at the newest sample on screen (the log holds it on the next one recorded)
            self._note_live_marker(number, float(self.plot_buffer.time()[-1]) if self.plot_buffer.count else 0.0)
        return number

    def _finish_timed_recording(self) -> None:
        """A recording of a set time has all its samples: stop it, and offer to replay it."""
        planned_s = self.live.planned_recording_s
        recorder = self.stop_recording()
        if recorder is None or recorder.error:
            return
        minutes, seconds = divmod(int(round(planned_s)), 60)
        self.banner.show_message(f"Recorded {minutes:02d}:{seconds:02d} ({recorder.samples_written:,} samples) to "
                                 f"{recorder.paths[-1]}", "info", topic="timed-recording",
                                 action=("Replay it", lambda: self.open_files([str(recorder.path)])))
        self.recording_finished.emit(recorder.path)

    def _update_record_label(self) -> None:
        if self.live is not None and self.live.recording_complete:
            self._finish_timed_recording()
        recorder = self.current_recorder()
        self._enable_marker_actions()
        self._show_notes_error(recorder)
        if recorder is None:
            self.record_label.setText("")
            self.recording_label.setText("not recording")
            return
        elapsed = int(recorder.elapsed_s)
        size = recorder.size_on_disk  # what the files take, compressed or not
        size_text = f"{size / 1e6:.1f} MB" if size >= 1e6 else f"{size / 1e3:.0f} kB"
        markers = f"  {recorder.markers_added} marker{'s' * (recorder.markers_added != 1)}" if recorder.markers_added else ""
        planned = self.live.planned_recording_s
        of = "" if planned is None else f" / {int(planned) // 60:02d}:{int(planned) % 60:02d}"
        text = f"● {recorder.paths[-1].name}  {elapsed // 60:02d}:{elapsed % 60:02d}{of}  {size_text}{markers}"
        self.record_label.setText(f"<span style='color:#e8514a'>{text}</span>")
        self.recording_label.setText("recording" if recorder.error is None else "recording stopped (error)")
