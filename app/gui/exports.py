"""Exports from the main window: the results CSV (as ``imuscope process`` writes it) and PNGs.

A mixin of :class:`app.gui.main_window.MainWindow`.
"""

from __future__ import annotations

from pathlib import Path

from pyqtgraph.Qt import QtCore, QtGui, QtWidgets

from app.gui.workers import ExportResultsJob


class Exports:
    """File → Export… (mixin)."""

    def _save_path(self, title: str, suggestion: str, pattern: str) -> str:
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, title, str(Path.home() / suggestion), pattern)
        return path

    def export_results_csv(self, path: str | None = None, index: slice | None = None) -> Path | None:
        """Write the loaded log's results, as shown (engine, ZUPT detector), in the layout
        ``imuscope process`` writes (interfaces.md, with the diagnostics), in the background;
        ``results_exported`` says when the file is complete. ``index``: only those rows (a
        selected range; times and positions as in the whole log). Returns the path being written."""
        if self.loaded is None:
            return None
        results = self.loaded.results if index is None else self.loaded.results.take(index)
        suffix = "" if index is None else f"-{results.time_s[0]:.0f}s-{results.time_s[-1]:.0f}s"
        path = path or self._save_path("Export results", f"{self.loaded.path.stem}{suffix}-results.csv",
                                       "CSV (*.csv);;Compressed CSV (*.csv.gz)")
        if not path:
            return None
        path = Path(path)
        self._start_job(ExportResultsJob(results, path), "export")
        self.statusBar().showMessage(f"Writing {path.name}…")
        return path

    def _on_results_exported(self, job, rows: int) -> None:
        self.statusBar().showMessage(f"Saved {job.path} ({rows:,} rows)", 5000)
        self.results_exported.emit(job.path)

    def save_report(self, path: str | None = None) -> Path | None:
        """File → Save report…: the loaded log as one HTML page (``imuscope report``'s, with the
        engine and detector on screen), written in the background; ``report_saved`` says when."""
        from app.gui import backend
        from app.gui.workers import ReportJob

        loaded = self.loaded
        if loaded is None:
            return None
        path = path or self._save_path("Save report", f"{loaded.path.stem}-report.html", "HTML page (*.html)")
        if not path:
            return None
        zupt = "no ZUPT" if not loaded.zupt else f"ZUPT ({loaded.zupt_preset} detector)"
        processing = f"engine {backend.engine_in_use(loaded.engine, offline=True)}, offline, {zupt}"
        self._start_job(ReportJob(loaded, processing, path, self.every_engine_spec()), "report")
        self.statusBar().showMessage(f"Writing {Path(path).name}…")
        return Path(path)

    def _on_report_saved(self, job, size: int) -> None:
        path = job.path
        self.statusBar().clearMessage()
        self.banner.show_message(f"Saved the report of {job.loaded.path.name} to {path} ({size / 1e3:.0f} kB)", "info",
                                 topic="report-saved",
                                 action=("Open it", lambda: QtGui.QDesktopServices.openUrl(QtCore.QUrl.fromLocalFile(str(path)))))
        self.report_saved.emit(path)

    def export_scene_png(self, path: str | None = None) -> Path | None:
        return self._export_png(path, "Export 3D view", "imuscope-3d.png", self.scene.render_image)

    def grab_image(self) -> QtGui.QImage:
        """The whole window as the user sees it. QWidget.grab() cannot see into the 3D view's
        native GL window, so the scene is rendered and drawn over its place."""
        image = self.grab().toImage()
        painter = QtGui.QPainter(image)
        painter.drawImage(self.scene_view.mapTo(self, QtCore.QPoint(0, 0)), self.scene.render_image())
        painter.end()
        return image

    def export_plots_png(self, path: str | None = None) -> Path | None:
        return self._export_png(path, "Export plots", "imuscope-plots.png", self.plots.grab)

    def _export_png(self, path, title: str, suggestion: str, render) -> Path | None:
        """``render()`` (a QImage or QPixmap) saved to ``path`` (asked for when None); None when
        cancelled or not written (the banner says so)."""
        path = path or self._save_path(title, suggestion, "PNG (*.png)")
        if not path:
            return None
        if not render().save(path):
            self.banner.show_message(f"Cannot write {path}", "error")
            return None
        return Path(path)
