"""Markers with notes: what a moment was, said while recording or afterwards on replay.

A part of the window (``imuscope.app.gui.session``) with its Markers dialog (Replay → Markers…, drawn by
``imuscope.app.gui.markers_dialog``). Live, M marks the moment in the recording
(``imuscope.app.gui.recording_controls``) and Shift+M marks it and asks for a note; the recorder keeps the
note beside the part of the recording that holds the marker. On replay M adds a marker at the
cursor and Shift+M one with a note; the dialog lists every marker (go to one, edit its note,
remove one), and each change is saved at once in the markers file beside the log
(``imuscope.core.logs.markers``): the log itself is never rewritten.
"""

from __future__ import annotations

import numpy as np
from pyqtgraph.Qt import QtCore, QtWidgets

from imuscope.app.gui.actions import make_action
from imuscope.app.gui.markers_dialog import MarkersDialog
from imuscope.core.logs.markers import (
    MAX_NOTE_CHARS,
    Marker,
    log_markers,
    marker_spans,
    recorded_markers,
    save_markers,
    sidecar_path,
    with_added,
    with_note,
    without,
)


class MarkersPart(QtCore.QObject):
    """Markers on replay and the notes of markers, live and on replay; the dashed lines in the
    live plots (the recording's markers and where the processing changed)."""

    def __init__(self, session, parent_widget, plots, range_part):
        """``plots``: where markers are drawn; ``range_part``: Select between markers selects there."""
        super().__init__(parent_widget)
        self.session, self.plots, self.range = session, plots, range_part
        self._replay_markers: list[Marker] = []  # the loaded log's markers, as shown
        self._recorded_markers: list[Marker] = []  # the loaded log's marker column
        self._markers_problem: str | None = None  # a damaged markers file: why nothing is changed
        self._markers_undo: list[
            list[Marker]
        ] = []  # the loaded log's markers before each change (Undo)
        self._marker_times = np.zeros(0)  # s: the loaded log's markers' times
        self.markers_dialog: MarkersDialog | None = None
        self._notes_error_shown: str | None = None  # the recorder's notes error the banner has said
        self._live_markers: list[
            tuple[float, int | str]
        ] = []  # (device time s, label): recording markers, processing changes
        self._recording_marker_times: dict[
            int, float
        ] = {}  # the recording's markers: number → time on screen (s)
        self._recording_marker_lines: dict[int, int] = {}  # number → its index in _live_markers
        self._build_actions(parent_widget)
        session.mode_changed.connect(self._on_mode)
        session.log_opened.connect(lambda loaded: self._show_markers())
        session.recording_changed.connect(self._on_recording_changed)

    def _build_actions(self, owner) -> None:
        self.marker_action = make_action(
            owner,
            "Add marker",
            self.add_marker,
            "M",
            tip="Mark this moment in the recording, or on a replay the cursor's "
            "(N and Shift+N jump between markers)",
        )
        self.marker_action.setEnabled(False)
        self.marker_note_action = make_action(
            owner,
            "Add marker with note…",
            self.add_marker_with_note,
            "Shift+M",
            tip="A marker, then a note saying what the moment was",
        )
        self.marker_note_action.setEnabled(False)
        self.markers_action = make_action(
            owner,
            "Markers…",
            self.show_markers,
            "Ctrl+M",
            tip="Every marker of the recording or the loaded log: go to one, edit its "
            "note, add or remove one",
        )
        self.next_marker_action = make_action(
            owner, "Next marker", lambda: self.jump_to_marker(+1), "N"
        )
        self.previous_marker_action = make_action(
            owner, "Previous marker", lambda: self.jump_to_marker(-1), "Shift+N"
        )
        self.between_markers_action = make_action(
            owner,
            "Select between markers",
            self.select_between_markers,
            "B",
            tip="Select from the marker before the cursor to the next one: its path, loop closure, statistics",
        )

    def _on_mode(self, mode: str) -> None:
        if mode == "live":  # a new connection: no lines yet
            self._live_markers = []
            self._recording_marker_times, self._recording_marker_lines = {}, {}
        if mode != "replay":  # the log's markers go with it
            self._replay_markers, self._recorded_markers, self._markers_problem = [], [], None
            self._markers_undo = []
            self._marker_times = np.zeros(0)
            self._refresh_markers_dialog()
        self._enable_marker_actions()

    def _on_recording_changed(self) -> None:
        self._enable_marker_actions()
        self._show_notes_error(self.session.recorder())

    def markers_in_log(self) -> tuple[list[Marker], list[Marker]]:
        """(shown, recorded) markers of the loaded log."""
        return self._replay_markers, self._recorded_markers

    def jump_to_marker(self, direction: int) -> None:
        """Seek to the next (+1) or previous (−1) marker of the loaded log."""
        if self.session.mode != "replay":
            return
        times = self._marker_times
        now = self.session.clock.position_s
        ahead = times[times > now + 1e-6] if direction > 0 else times[times < now - 1e-6]
        if not len(ahead):
            self.session.status.showMessage(
                "No further marker" if len(times) else "This log has no markers", 3000
            )
            return
        self.session.seek_requested.emit(float(ahead[0] if direction > 0 else ahead[-1]))

    def mark_live_change(self, text: str) -> None:
        """Live: a labelled dashed line in the plots at the newest sample, where the processing
        changed (engine, parameters, detector), so what came before and after is told apart."""
        buffer = self.session.plot_buffer
        if self.session.mode != "live" or not buffer.count:
            return
        self._live_markers.append((float(buffer.time()[-1]), text))
        self._redraw_live_markers()

    # --- replay ----------------------------------------------------------------------------
    def _show_markers(self) -> None:
        """The loaded log's markers: those of its marker column, with the notes and the added ones
        of its markers file; a damaged markers file is named in a banner and left untouched."""
        block = self.session.loaded.block
        self._recorded_markers = recorded_markers(block)
        self._replay_markers, self._markers_problem = log_markers(block, self.session.loaded.path)
        self._markers_undo = []  # the markers before each change of this log's
        if self._markers_problem:
            self.session.banner.show_message(self._markers_problem, "warning", topic="markers-file")
        self._draw_replay_markers()
        self._enable_marker_actions()

    def _draw_replay_markers(self) -> None:
        markers = self._replay_markers
        self._marker_times = np.array([m.time_s for m in markers], dtype=float)
        self.plots.set_markers(self._marker_times, [m.label for m in markers])
        self._refresh_markers_dialog()

    def _replay_markers_editable(self) -> bool:
        if self.session.mode != "replay" or self.session.loaded is None:
            return False
        if self._markers_problem:
            self.session.banner.show_message(
                f"{sidecar_path(self.session.loaded.path).name} is damaged, so markers are not changed: "
                f"mend or remove it first",
                "warning",
                topic="markers-file",
            )
            return False
        return True

    def select_between_markers(self) -> tuple[float, float] | None:
        """Replay → Select between markers (B): the stretch from the marker at or before the cursor
        to the next one becomes the selected range (its path and statistics in the range panel)."""
        if self.session.mode != "replay":
            return None
        now = self.session.clock.position_s
        spans = [
            (a, b)
            for a, b in marker_spans(self._replay_markers)
            if a.time_s <= now + 1e-6 < b.time_s
        ]
        if not spans:
            self.session.status.showMessage("The cursor is not between two markers", 4000)
            return None
        first, second = spans[-1]
        self.range.select_range(first.time_s, second.time_s)
        self.session.status.showMessage(
            f"Selected from marker {first.number} to marker {second.number}", 4000
        )
        return first.time_s, second.time_s

    def add_replay_marker(self, note: str = "") -> Marker | None:
        """A marker at the replay's cursor (M on replay), saved beside the log; None if it cannot be."""
        if not self._replay_markers_editable():
            return None
        markers, marker = with_added(
            self._replay_markers, self._recorded_markers, self.session.clock.position_s, note
        )
        if not self._change_replay_markers(markers):
            return None
        self.session.status.showMessage(
            f"Marker {marker.number} added at {marker.time_s:.3f} s", 4000
        )
        return marker

    def set_replay_marker_note(self, number: int, note: str) -> bool:
        if not self._replay_markers_editable():
            return False
        return self._change_replay_markers(with_note(self._replay_markers, number, note))

    def remove_replay_marker(self, number: int) -> bool:
        """Take a marker away: an added one is forgotten; a recorded one is hidden (the log keeps it)."""
        if not self._replay_markers_editable():
            return False
        done = self._change_replay_markers(without(self._replay_markers, number))
        if done:
            self.session.status.showMessage(f"Marker {number} removed", 4000)
        return done

    def undo_marker_change(self) -> bool:
        """The Markers dialog's Undo (Ctrl+Z there): the markers as they were before the last change
        (an added, removed or noted marker), saved again."""
        if not self._markers_undo or not self._replay_markers_editable():
            return False
        previous = self._markers_undo.pop()
        if not self._change_replay_markers(previous, undoable=False):
            self._markers_undo.append(previous)
            return False
        self.session.status.showMessage("Marker change undone", 3000)
        return True

    def _change_replay_markers(self, markers: list[Marker], undoable: bool = True) -> bool:
        """Save ``markers`` beside the log, then show them; a refused write changes nothing."""
        before = list(self._replay_markers)
        try:
            save_markers(self.session.loaded.path, markers, self._recorded_markers)
        except OSError as exc:
            self.session.banner.show_message(
                f"Cannot save the markers beside the log: {sidecar_path(self.session.loaded.path)}: "
                f"{exc.strerror or exc}",
                "error",
                topic="markers-file",
            )
            self._refresh_markers_dialog()  # the table goes back to what is saved
            return False
        if undoable and markers != before:
            self._markers_undo.append(before)
        self._replay_markers = markers
        self._draw_replay_markers()
        return True

    # --- live ------------------------------------------------------------------------------
    def set_live_marker_note(self, number: int, note: str) -> bool:
        """The note of a marker of the recording in progress (kept beside its file by the recorder)."""
        recorder = self.session.recorder()
        if recorder is None:
            return False
        try:
            recorder.set_marker_note(number, note)
        except ValueError as exc:
            self.session.status.showMessage(str(exc), 4000)
            return False
        self._show_notes_error(recorder)
        index = self._recording_marker_lines.get(number)
        if index is not None and index < len(
            self._live_markers
        ):  # the marker's line in the plots gets the note too
            time_s, _ = self._live_markers[index]
            self._live_markers[index] = (
                time_s,
                Marker(number, time_s, recorder.marker_note(number)).label,
            )
        self._redraw_live_markers()
        self._refresh_markers_dialog()
        return True

    def _redraw_live_markers(self) -> None:
        """Live: every marker line (the recording's, the processing changes) at its time before the newest sample."""
        if self._live_markers:
            times, labels = zip(*self._live_markers)
            newest = (
                float(self.session.plot_buffer.time()[-1])
                if self.session.plot_buffer.count
                else 0.0
            )
            self.plots.set_markers(times, labels, offset_s=newest)

    def _show_notes_error(self, recorder) -> None:
        """A markers file the disk refused while recording (the recording goes on): said once."""
        if (
            recorder is not None
            and recorder.notes_error
            and recorder.notes_error != self._notes_error_shown
        ):
            self._notes_error_shown = recorder.notes_error
            self.session.banner.show_message(recorder.notes_error, "error", topic="markers-file")

    def _note_live_marker(self, number: int, time_s: float) -> None:
        """Live: marker ``number`` of the recording was set with the newest sample at ``time_s``."""
        if number == 1:  # a new recording numbers from 1 again
            self._recording_marker_times, self._recording_marker_lines = {}, {}
        self._recording_marker_times[number] = time_s
        self._recording_marker_lines[number] = len(self._live_markers)
        self._live_markers.append((time_s, str(number)))
        self._redraw_live_markers()
        self._refresh_markers_dialog()

    def _recording_markers(self) -> list[Marker]:
        recorder = self.session.recorder()
        if recorder is None:
            return []
        return [
            Marker(number, time_s, recorder.marker_note(number), recorded=True)
            for number, time_s in self._recording_marker_times.items()
        ]

    # --- both ------------------------------------------------------------------------------
    def markers_shown(self) -> list[Marker]:
        """The markers on screen: the loaded log's, or live the recording's."""
        return self._replay_markers if self.session.mode == "replay" else self._recording_markers()

    def add_marker(self) -> int | None:
        """File → Add marker (M): mark the moment in the recording, or on a replay add a marker at
        the cursor; its number, or None."""
        if self.session.mode == "replay":
            marker = self.add_replay_marker()
            return None if marker is None else marker.number
        number = self.session.live.add_marker() if self.session.live is not None else None
        if number is None:
            self.session.status.showMessage("Markers go into a recording: press Record first", 4000)
        else:
            self.session.status.showMessage(f"Marker {number} set", 3000)
            self.session.live_marker_added.emit(
                number,
                float(self.session.plot_buffer.time()[-1])
                if self.session.plot_buffer.count
                else 0.0,
            )
            # shown live at the newest sample on screen (the log holds it on the next one recorded)
            self._note_live_marker(
                number,
                float(self.session.plot_buffer.time()[-1])
                if self.session.plot_buffer.count
                else 0.0,
            )
        return number

    def _enable_marker_actions(self) -> None:
        """M and Shift+M: while recording, and on a replay."""
        recorder = self.session.recorder()
        enabled = (self.session.mode == "replay" and self.session.loaded is not None) or (
            recorder is not None and recorder.error is None
        )
        self.marker_action.setEnabled(enabled)
        self.marker_note_action.setEnabled(enabled)

    def add_marker_with_note(self) -> int | None:
        """Shift+M: a marker now (recording) or at the cursor (replay), then its note is asked for."""
        if self.session.mode == "replay":
            marker = self.add_replay_marker()
            number = None if marker is None else marker.number
        else:
            number = self.add_marker()
        if number is not None:
            self._ask_note(number)
        return number

    def _ask_note(self, number: int) -> QtWidgets.QInputDialog:
        """A non-modal question for marker ``number``'s note (the device and the replay go on)."""
        dialog = QtWidgets.QInputDialog(self.session.dialog_parent)
        dialog.setWindowTitle(f"Marker {number}")
        dialog.setLabelText(f"Note for marker {number} (up to {MAX_NOTE_CHARS} characters):")
        dialog.setTextValue("")
        dialog.textValueSelected.connect(lambda text: self._note_given(number, text))
        dialog.finished.connect(dialog.deleteLater)
        self.note_dialog = dialog
        dialog.open()
        return dialog

    def _note_given(self, number: int, note: str) -> None:
        if self.session.mode == "replay":
            self.set_replay_marker_note(number, note)
        else:
            self.set_live_marker_note(number, note)

    def show_markers(self) -> MarkersDialog:
        """Replay → Markers… (Ctrl+M): the markers of the loaded log or of the recording in progress."""
        dialog = self.markers_dialog
        if dialog is None:
            dialog = self.markers_dialog = MarkersDialog(self.session.dialog_parent)
            dialog.go_to.connect(self.session.seek_requested.emit)
            dialog.note_edited.connect(self._note_given)
            dialog.add_requested.connect(self.add_replay_marker)
            dialog.remove_requested.connect(self.remove_replay_marker)
            dialog.undo_requested.connect(self.undo_marker_change)
        self._refresh_markers_dialog()
        dialog.show()
        dialog.raise_()
        return dialog

    def _refresh_markers_dialog(self) -> None:
        dialog = self.markers_dialog
        if dialog is None:
            return
        if self.session.mode == "replay" and self.session.loaded is not None:
            name = self.session.loaded.path.name
            problem = self._markers_problem
            summary = (
                f"{name}: {len(self._replay_markers)} marker(s). M adds one at the cursor, Shift+M one with "
                f"a note; notes and added markers are kept in {sidecar_path(name).name}, the log is not "
                "changed."
                if not problem
                else problem
            )
            dialog.show_markers(
                self._replay_markers,
                summary,
                replay=True,
                editable=not problem,
                can_undo=bool(self._markers_undo),
            )
            return
        recorder = self.session.recorder()
        if recorder is None:
            dialog.show_markers(
                [],
                "Markers go into a recording: press Record, then M marks the moment "
                "(Shift+M with a note). A replay lists its log's markers here.",
                False,
                False,
            )
            return
        summary = (
            f"Recording {recorder.paths[-1].name}: M marks the moment, Shift+M with a note. Times are the "
            "newest sample on screen when it was set; the log marks the next sample recorded."
        )
        dialog.show_markers(self._recording_markers(), summary, replay=False, editable=True)
