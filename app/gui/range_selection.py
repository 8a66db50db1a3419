"""A time range of a loaded log: marked at the cursor ([ and ]), taken from the plots' view, or
dragged in any plot; a panel under the 3D view lists each channel's statistics over it (copied as
text for a spreadsheet), and File → Export range as log… cuts it out as a CSV v1 log of its own, with the
source's header (device, calibration), to replay, calibrate or process.

A part of the window (``imuscope.app.gui.session``): it owns the panel, the range actions and the analyses'
dialogs; the range itself is drawn and dragged in the plots (``PlotPanel.selected_range``).
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

from pyqtgraph.Qt import QtCore, QtWidgets

from imuscope.app.gui.actions import make_action
from imuscope.app.gui.exports import ask_save_path
from imuscope.core.session.range_stats import (
    channel_statistics,
    range_slice,
    significant,
    stats_table_text,
)
from imuscope.app.gui.workers import AnalysisJob, ExportLogJob
from imuscope.core.motion.gait import describe_gait, walk_gait
from imuscope.core.motion.distance import describe_trajectory, summarise_trajectory

RANGE_PANEL_HEIGHT_PX = 330  # about a dozen table rows
STATS_DELAY_MS = 60  # a dragged range's statistics are recomputed once it rests this long (a pass over each column)
COLUMNS = ("plot", "channel", "mean", "sd", "rms", "min", "max", "change")
HINT = (
    "No range selected. In a replay press [ and ] at the cursor, or Replay → Select the visible "
    "range; drag its edges in any plot."
)


class RangePanel(QtWidgets.QWidget):
    """The range panel: what the range is, a table of statistics, and its actions."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.summary = QtWidgets.QLabel(HINT)
        self.summary.setWordWrap(True)
        self.table = QtWidgets.QTableWidget(0, len(COLUMNS))
        self.table.setHorizontalHeaderLabels(COLUMNS)
        self.table.verticalHeader().setVisible(False)
        self.table.verticalHeader().setDefaultSectionSize(
            self.fontMetrics().height() + 6
        )  # compact rows
        self.table.setAlternatingRowColors(True)
        self.table.setEditTriggers(QtWidgets.QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.horizontalHeader().setSectionResizeMode(
            QtWidgets.QHeaderView.ResizeMode.ResizeToContents
        )
        self.noise_button = QtWidgets.QPushButton("Noise (Allan)…")
        self.noise_button.setToolTip(
            "Allan deviation of a still range: random walk and bias instability"
        )
        self.spectrum_button = QtWidgets.QPushButton("Spectrum…")
        self.spectrum_button.setToolTip(
            "Amplitude spectral density: noise floor and vibration lines"
        )
        self.copy_button = QtWidgets.QPushButton("Copy")
        self.copy_button.setToolTip("The statistics as tab-separated text, for a spreadsheet")
        self.export_button = QtWidgets.QPushButton("Export range as log…")
        self.results_button = QtWidgets.QPushButton("Export range results…")
        self.results_button.setToolTip(
            "The range's rows of the results CSV, as imuscope process writes it"
        )
        self.clear_button = QtWidgets.QPushButton("Clear")
        # two rows (look at it, take it out) so the panel never widens the 3D view's column
        buttons = QtWidgets.QGridLayout()
        rows = (
            (self.noise_button, self.spectrum_button, self.copy_button),
            (self.export_button, self.results_button, self.clear_button),
        )
        for r, row in enumerate(rows):
            for c, button in enumerate(row):
                buttons.addWidget(button, r, c)
        buttons.setColumnStretch(len(rows[0]), 1)
        layout = QtWidgets.QVBoxLayout(self)
        layout.setContentsMargins(4, 2, 4, 2)
        layout.addWidget(self.summary)
        layout.addWidget(self.table, 1)
        layout.addLayout(buttons)
        self.text = ""  # what Copy puts on the clipboard
        self.show_empty()

    def show_empty(self) -> None:
        self.summary.setText(HINT)
        self.table.setRowCount(0)
        self.text = ""
        for button in self.buttons():
            button.setEnabled(False)

    def buttons(self) -> tuple:
        return (
            self.noise_button,
            self.spectrum_button,
            self.copy_button,
            self.export_button,
            self.results_button,
            self.clear_button,
        )

    def show_stats(
        self, rows, start_s: float, stop_s: float, samples: int, trajectory: str = ""
    ) -> None:
        """``trajectory``: the line of ``imuscope.core.motion.distance.describe_trajectory`` for the range."""
        heading = (
            f"{start_s:.3f} s → {stop_s:.3f} s · {stop_s - start_s:.3f} s · {samples:,} samples"
        )
        self.summary.setText(heading + (f"\nTrajectory: {trajectory}" if trajectory else ""))
        self.table.setRowCount(len(rows))
        for r, row in enumerate(rows):
            unit = f" ({row.unit})" if row.unit else ""
            if row.flag:
                numbers = [f"set {100 * row.share:.1f} %" if row.count else "–", "", "", "", "", ""]
            else:
                numbers = [
                    significant(v)
                    for v in (row.mean, row.sd, row.rms, row.minimum, row.maximum, row.change)
                ]
            for c, text in enumerate([row.plot + unit, row.channel, *numbers]):
                item = QtWidgets.QTableWidgetItem(text)
                if c >= 2:
                    item.setTextAlignment(
                        QtCore.Qt.AlignmentFlag.AlignRight | QtCore.Qt.AlignmentFlag.AlignVCenter
                    )
                self.table.setItem(r, c, item)
        self.text = stats_table_text(rows, start_s, stop_s, samples, trajectory)
        for button in self.buttons():
            button.setEnabled(True)


class RangePart(QtCore.QObject):
    """Replay → ranges: select one, its statistics, its noise and spectrum, cut it out."""

    range_exported = QtCore.Signal(object)  # Path of a range cut out as a log, written completely
    noise_shown = QtCore.Signal(object)  # the NoiseDialog of a range, once computed
    spectrum_shown = QtCore.Signal(object)  # the SpectrumDialog of a range, once computed

    def __init__(
        self, session, parent_widget, plots, splitter: QtWidgets.QSplitter, exports, markers_in_log
    ):
        """The panel goes into ``splitter`` under the 3D view, hidden until a range is selected;
        ``exports``: the ExportsPart (the range's results); ``markers_in_log()``: (shown,
        recorded) markers of the loaded log, whose notes go with a cut."""
        super().__init__(parent_widget)
        self.session, self.plots, self.splitter, self.exports = session, plots, splitter, exports
        self._markers_in_log = markers_in_log
        self._parent_widget = parent_widget
        self._build_range_panel(splitter)
        plots.range_dragged.connect(lambda start, stop: self._range_timer.start())
        self.actions = self._build_range_actions()
        self.export_range_action.setEnabled(False)
        session.mode_changed.connect(lambda mode: None if mode == "replay" else self.clear_range())
        session.log_opened.connect(
            lambda loaded: self.clear_range()
        )  # a range of the previous log means nothing here
        session.results_shown.connect(
            self.show_stats
        )  # a reprocessed log: the same range, the new results

    def _action(self, *args, **kwargs):
        return make_action(self._parent_widget, *args, **kwargs)

    def _build_range_panel(self, splitter: QtWidgets.QSplitter) -> None:
        self.range_panel = RangePanel()
        splitter.addWidget(self.range_panel)
        self.range_panel.hide()
        self.range_panel.noise_button.clicked.connect(self.show_range_noise)
        self.range_panel.spectrum_button.clicked.connect(self.show_range_spectrum)
        self.range_panel.copy_button.clicked.connect(self.copy_range_stats)
        self.range_panel.export_button.clicked.connect(lambda: self.export_range_log())
        self.range_panel.results_button.clicked.connect(lambda: self.export_range_results())
        self.range_panel.clear_button.clicked.connect(self.clear_range)
        self._range_timer = QtCore.QTimer(self, singleShot=True, interval=STATS_DELAY_MS)
        self._range_timer.timeout.connect(self.show_stats)

    def _build_range_actions(self) -> list:
        self.mark_start_action = self._action(
            "Range start at the cursor",
            self.mark_range_start,
            "[",
            tip="Start the selected range at the time cursor",
        )
        self.mark_end_action = self._action(
            "Range end at the cursor",
            self.mark_range_end,
            "]",
            tip="End the selected range at the time cursor",
        )
        self.visible_range_action = self._action(
            "Select the visible range", self.select_visible_range, tip="Select what the plots show"
        )
        self.zoom_range_action = self._action(
            "Zoom to the range",
            self.zoom_to_range,
            "Z",
            tip="Show the selected range across the plots' width",
        )
        self.clear_range_action = self._action("Clear range", self.clear_range, "Escape")
        self.export_range_action = self._action(
            "Export range as log…", lambda: self.export_range_log()
        )
        return [
            self.mark_start_action,
            self.mark_end_action,
            self.visible_range_action,
            self.zoom_range_action,
            self.clear_range_action,
        ]

    def zoom_to_range(self) -> None:
        """The plots show the selected range, with a twentieth of it either side."""
        chosen = self.plots.selected_range
        if self.session.mode != "replay" or chosen is None:
            return
        margin = 0.05 * (chosen[1] - chosen[0])
        self.plots.set_x_window(chosen[0] - margin, chosen[1] + margin)

    # --- choosing ----------------------------------------------------------------------------
    def mark_range_start(self) -> None:
        """Start the range at the cursor; it ends where it did, or at the log's end."""
        if self.session.mode != "replay":
            return
        now, current = self.session.clock.position_s, self.plots.selected_range
        self.select_range(
            now, current[1] if current and current[1] > now else self.session.clock.stop_s
        )

    def mark_range_end(self) -> None:
        """End the range at the cursor; it starts where it did, or at the log's start."""
        if self.session.mode != "replay":
            return
        now, current = self.session.clock.position_s, self.plots.selected_range
        self.select_range(
            current[0] if current and current[0] < now else self.session.clock.start_s, now
        )

    def select_visible_range(self) -> None:
        if self.session.mode == "replay":
            self.select_range(*self.plots.x_window())

    def select_range(self, start_s: float, stop_s: float) -> None:
        """Select ``start_s``–``stop_s`` (clipped to the log) and show its statistics."""
        if self.session.mode != "replay":
            return
        start_s, stop_s = sorted((start_s, stop_s))
        start_s = min(max(start_s, self.session.clock.start_s), self.session.clock.stop_s)
        stop_s = min(max(stop_s, self.session.clock.start_s), self.session.clock.stop_s)
        self.plots.set_range(start_s, stop_s)
        if not self.range_panel.isVisible():
            self.range_panel.show()
            height = self.splitter.height()
            self.splitter.setSizes([height - RANGE_PANEL_HEIGHT_PX, RANGE_PANEL_HEIGHT_PX])
        self.show_stats()

    def clear_range(self) -> None:
        self._range_timer.stop()
        self.plots.clear_range()
        self.range_panel.show_empty()
        self.range_panel.hide()
        self.export_range_action.setEnabled(False)

    def range_samples(self) -> slice | None:
        chosen = self.plots.selected_range
        if self.session.loaded is None or chosen is None:
            return None
        return range_slice(self.session.loaded.block.time_s, *chosen)

    def _samples_to_take(self) -> slice | None:
        """The range's samples for an action on them (analysis, export); None when it holds none."""
        index = self.range_samples()
        return None if index is None or index.stop <= index.start else index

    def show_stats(self) -> None:
        index = self.range_samples()
        if index is None or self.session.mode != "replay":
            return
        rows = channel_statistics(
            self.session.replay_columns.__getitem__, index, tuple(self.plots.shown_specs())
        )
        results = self.session.loaded.results
        trajectory = summarise_trajectory(
            results.time_s[index], self.session.replay_pos[index], results.vel_mps[index]
        )
        text = describe_trajectory(trajectory)
        gait = walk_gait(
            self.session.loaded.block.take(index), results.take(index), whole_walk=False
        )
        if gait is not None:  # two strides or more of a foot-mounted walk in the range
            text += f"\nGait: {describe_gait(gait)}"
        self.range_panel.show_stats(
            rows, *self.plots.selected_range, index.stop - index.start, text
        )
        self.export_range_action.setEnabled(index.stop > index.start)

    def copy_range_stats(self) -> None:
        if self.range_panel.text:
            QtWidgets.QApplication.clipboard().setText(self.range_panel.text)
            self.session.status.showMessage("Range statistics copied", 3000)

    # --- its noise and its spectrum ----------------------------------------------------------
    def show_range_noise(self) -> None:
        """Compute the range's Allan deviation in the background; a dialog shows it
        (``noise_shown`` says when); a stretch that cannot give figures (moving, too short) says why."""
        from imuscope.core.analysis.allan import still_allan_report

        self._analyse_range(
            "noise",
            still_allan_report,
            "Allan deviation",
            self._on_noise_done,
            "Cannot compute the noise of the range",
        )

    def show_range_spectrum(self) -> None:
        """Compute the range's spectra in the background; a dialog shows them (``spectrum_shown``
        says when)."""
        from imuscope.core.analysis.spectrum import spectra_and_spectrograms

        self._analyse_range(
            "spectrum",
            spectra_and_spectrograms,
            "spectrum",
            self._on_spectrum_done,
            "Cannot compute the spectrum of the range",
        )

    def _analyse_range(self, role: str, analyse, what: str, show, failure: str) -> None:
        """``analyse`` the range's samples in the background; ``show(job, result, range_s)`` shows the result."""
        index = self._samples_to_take()
        if index is None:
            return
        self.session.jobs.start(
            AnalysisJob(role, self.session.loaded.block.take(index), analyse, what),
            partial(show, range_s=self.plots.selected_range),
            failure,
            announced=True,
        )
        self.session.status.showMessage(f"Computing the {what}…")

    def _on_noise_done(self, job, report: dict, range_s) -> None:
        from imuscope.app.gui.noise_dialog import NoiseDialog

        self.session.status.clearMessage()
        self.noise_dialog = NoiseDialog(
            report, self._range_title(range_s), self.session.dialog_parent
        )
        self.noise_dialog.show()
        self.noise_shown.emit(self.noise_dialog)

    def _range_title(self, range_s) -> str:
        """ "file, start–stop s": which range an analysis dialog shows."""
        start_s, stop_s = range_s
        name = self.session.loaded.path.name if self.session.loaded is not None else "range"
        return f"{name}, {start_s:.1f}–{stop_s:.1f} s"

    def _on_spectrum_done(self, job, result, range_s) -> None:
        from imuscope.app.gui.spectrum_dialog import SpectrumDialog

        report, spectrograms = result
        self.session.status.clearMessage()
        self.spectrum_dialog = SpectrumDialog(
            report,
            self._range_title(range_s),
            self.session.dialog_parent,
            spectrograms=spectrograms,
        )
        self.spectrum_dialog.show()
        self.spectrum_shown.emit(self.spectrum_dialog)

    # --- cutting it out ----------------------------------------------------------------------
    def export_range_log(self, path: str | None = None) -> Path | None:
        """Write the range's samples as a CSV v1 log (the source's header, plus where it was cut
        from) in the background; ``range_exported`` says when complete. Returns the path."""
        index = self._samples_to_take()
        if index is None:
            return None
        start_s, stop_s = self.plots.selected_range
        source = self.session.loaded.path
        path = path or ask_save_path(
            self.session.dialog_parent,
            "Export range as log",
            f"{source.stem}-{start_s:.0f}s-{stop_s:.0f}s.csv",
            "CSV log (*.csv);;Compressed CSV log (*.csv.gz)",
        )
        if not path:
            return None
        header = {
            key: value
            for key, value in self.session.loaded.header.items()
            if key not in ("cut_from", "cut_range_s")
        }
        header.update({"cut_from": source.name, "cut_range_s": f"{start_s:.6f} to {stop_s:.6f}"})

        def inside(markers):  # the range's markers: their notes go with the cut
            return [m for m in markers if start_s <= m.time_s <= stop_s]

        shown, recorded = self._markers_in_log()
        markers = (inside(shown), inside(recorded))
        job = ExportLogJob(self.session.loaded.block.take(index), header, path, markers)
        job.inputs = (self.session.loaded.path,)  # a cut never replaces the log it is cut from
        self.session.jobs.start(
            job,
            self._on_range_exported,
            "Cannot export the range",
            announced=True,
            finish_on_close=True,
        )
        self.session.status.showMessage(f"Writing {Path(path).name}…")
        return Path(path)

    def export_range_results(self, path: str | None = None) -> Path | None:
        """The range's rows of the results CSV (File → Export results CSV… writes them all)."""
        index = self._samples_to_take()
        if index is None:
            return None
        return self.exports.export_results_csv(path, index)

    def _on_range_exported(self, job, rows: int) -> None:
        self.session.status.showMessage(f"Saved {job.path} ({rows:,} samples)", 5000)
        self.range_exported.emit(job.path)
