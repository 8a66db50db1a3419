"""File → Export…: the results CSV (as ``imuscope process`` writes it), the report page, PNGs.

A part of the window (``imuscope.app.gui.session``): it owns the export actions, enabled while a log is
replayed, and says when a file is complete with its signals.
"""

from __future__ import annotations

from pathlib import Path

from pyqtgraph.Qt import QtCore, QtGui, QtWidgets

from imuscope.core.session import backend
from imuscope.app.gui.actions import make_action
from imuscope.app.gui.workers import ExportResultsJob, ReportJob


def ask_save_path(parent, title: str, suggestion: str, pattern: str) -> str:
    """A save dialog prefilled with ``suggestion`` in the home folder; "" when cancelled."""
    path, _ = QtWidgets.QFileDialog.getSaveFileName(
        parent, title, str(Path.home() / suggestion), pattern
    )
    return path


class ExportsPart(QtCore.QObject):
    """The results CSV, the report and the PNG exports; ``scene`` and ``plots`` are drawn from."""

    results_exported = QtCore.Signal(object)  # Path of a results CSV written completely
    report_saved = QtCore.Signal(object)  # Path of File → Save report…'s page, written completely

    def __init__(self, session, parent_widget, scene, plots):
        super().__init__(parent_widget)
        self.session = session
        self.scene, self.plots = scene, plots
        self.export_csv_action = make_action(
            parent_widget, "Export results CSV…", lambda: self.export_results_csv()
        )
        self.export_3d_action = make_action(
            parent_widget, "Export 3D view PNG…", lambda: self.export_scene_png()
        )
        self.export_plots_action = make_action(
            parent_widget, "Export plots PNG…", lambda: self.export_plots_png()
        )
        self.report_action = make_action(
            parent_widget,
            "Save report…",
            lambda: self.save_report(),
            tip="The loaded log as one HTML page: what it holds, its trajectory and charts, every engine's scores",
        )
        for action in (self.export_csv_action, self.report_action):
            action.setEnabled(False)
        session.mode_changed.connect(self._on_mode)

    def _on_mode(self, mode: str) -> None:
        for action in (self.export_csv_action, self.report_action):  # they need a loaded log
            action.setEnabled(mode == "replay")

    def _ask(self, title: str, suggestion: str, pattern: str) -> str:
        return ask_save_path(self.session.dialog_parent, title, suggestion, pattern)

    def export_results_csv(
        self, path: str | None = None, index: slice | None = None
    ) -> Path | None:
        """Write the loaded log's results, as shown (engine, ZUPT detector), in the layout
        ``imuscope process`` writes (interfaces.md, with the diagnostics), in the background;
        ``results_exported`` says when the file is complete. ``index``: only those rows (a
        selected range; times and positions as in the whole log). Returns the path being written."""
        loaded = self.session.loaded
        if loaded is None:
            return None
        results = loaded.results if index is None else loaded.results.take(index)
        suffix = "" if index is None else f"-{results.time_s[0]:.0f}s-{results.time_s[-1]:.0f}s"
        path = path or self._ask(
            "Export results",
            f"{loaded.path.stem}{suffix}-results.csv",
            "CSV (*.csv);;Compressed CSV (*.csv.gz)",
        )
        if not path:
            return None
        path = Path(path)
        job = ExportResultsJob(results, path)
        job.inputs = (loaded.path,)  # the results never replace the log they come from
        self.session.jobs.start(
            job,
            self._on_results_exported,
            "Cannot export the results",
            announced=True,
            finish_on_close=True,
        )
        self.session.status.showMessage(f"Writing {path.name}…")
        return path

    def _on_results_exported(self, job, rows: int) -> None:
        self.session.status.showMessage(f"Saved {job.path} ({rows:,} rows)", 5000)
        self.results_exported.emit(job.path)

    def save_report(self, path: str | None = None) -> Path | None:
        """File → Save report…: the loaded log as one HTML page (``imuscope report``'s, with the
        engine and detector on screen), written in the background; ``report_saved`` says when."""
        loaded = self.session.loaded
        if loaded is None:
            return None
        path = path or self._ask(
            "Save report", f"{loaded.path.stem}-report.html", "HTML page (*.html)"
        )
        if not path:
            return None
        detector = "automatic" if loaded.zupt_preset == "auto" else loaded.zupt_preset
        zupt = "no ZUPT" if not loaded.zupt else f"ZUPT ({detector} detector)"
        processing = f"engine {backend.engine_in_use(loaded.engine, offline=True)}, offline, {zupt}"
        job = ReportJob(loaded, processing, path, self.session.every_engine_spec())
        job.inputs = (loaded.path,)
        self.session.jobs.start(
            job, self._on_report_saved, "Cannot save the report", announced=True
        )
        self.session.status.showMessage(f"Writing {Path(path).name}…")
        return Path(path)

    def _on_report_saved(self, job, size: int) -> None:
        path = job.path
        self.session.status.clearMessage()
        self.session.banner.show_message(
            f"Saved the report of {job.loaded.path.name} to {path} ({size / 1e3:.0f} kB)",
            "info",
            topic="report-saved",
            action=(
                "Open it",
                lambda: QtGui.QDesktopServices.openUrl(QtCore.QUrl.fromLocalFile(str(path))),
            ),
        )
        self.report_saved.emit(path)

    def export_scene_png(self, path: str | None = None) -> Path | None:
        return self._export_png(path, "Export 3D view", "imuscope-3d.png", self.scene.render_image)

    def export_plots_png(self, path: str | None = None) -> Path | None:
        return self._export_png(path, "Export plots", "imuscope-plots.png", self.plots.grab)

    def _export_png(self, path, title: str, suggestion: str, render) -> Path | None:
        """``render()`` (a QImage or QPixmap) saved to ``path`` (asked for when None); None when
        cancelled or not written (the banner says so)."""
        path = path or self._ask(title, suggestion, "PNG (*.png)")
        if not path:
            return None
        if not render().save(path):
            self.session.banner.show_message(f"Cannot write {path}", "error")
            return None
        return Path(path)
