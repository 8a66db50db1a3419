"""The frame of an analysis of a range (noise, spectrum): a summary line, a row of log-log
plots, the figures as selectable text (or, in red, why there are none), Save PNG and Close.

Non-modal: the window stays usable while one is open.
"""

from __future__ import annotations

import pyqtgraph as pg
from pyqtgraph.Qt import QtCore, QtGui, QtWidgets

from imuscope.core.session.plot_table import X_COLOUR, Y_COLOUR, Z_COLOUR

AXIS_COLOURS = tuple(zip("xyz", (X_COLOUR, Y_COLOUR, Z_COLOUR)))


class AnalysisDialog(QtWidgets.QDialog):
    """Subclasses add their plots with :meth:`add_log_plot` and end with :meth:`finish`."""

    picture_name = "analysis.png"  # Save PNG's suggestion

    def __init__(self, title: str, summary: str, parent=None):
        super().__init__(parent)
        self.setWindowTitle(title)
        self._layout = QtWidgets.QVBoxLayout(self)
        self._layout.addWidget(QtWidgets.QLabel(summary))
        self._plot_row = QtWidgets.QHBoxLayout()
        self._layout.addLayout(self._plot_row, 1)
        self.plots: dict[str, pg.PlotWidget] = {}

    def add_log_plot(
        self, key: str, title: str, x_label: str, y_label: str, into=None
    ) -> pg.PlotWidget:
        """A log-log plot in the row under the summary (or in the layout ``into``)."""
        plot = pg.PlotWidget(title=title)
        plot.setLogMode(x=True, y=True)
        plot.showGrid(x=True, y=True, alpha=0.25)
        plot.setLabel("bottom", x_label)
        plot.setLabel("left", y_label)
        plot.getAxis("left").enableAutoSIPrefix(
            False
        )  # "(x0.001)" on a log axis reads as a unit change
        plot.addLegend(offset=(-10, 10))
        self.plots[key] = plot
        (into if into is not None else self._plot_row).addWidget(plot)
        return plot

    def add_page(
        self, tabs: QtWidgets.QTabWidget | None, title: str
    ) -> tuple[QtWidgets.QTabWidget, QtWidgets.QHBoxLayout]:
        """A page of plots side by side in ``tabs`` (made in the plot row when None)."""
        if tabs is None:
            tabs = QtWidgets.QTabWidget()
            self._plot_row.addWidget(tabs)
        page = QtWidgets.QWidget()
        row = QtWidgets.QHBoxLayout(page)
        row.setContentsMargins(0, 0, 0, 0)
        tabs.addTab(page, title)
        return tabs, row

    def finish(self, figures: str, refusal: str | None = None, size=(1000, 620)) -> None:
        """The figures under the plots (``refusal`` instead, in red), then the buttons."""
        self.figures = QtWidgets.QLabel(refusal or figures)
        self.figures.setTextInteractionFlags(QtCore.Qt.TextInteractionFlag.TextSelectableByMouse)
        self.figures.setFont(
            QtGui.QFontDatabase.systemFont(QtGui.QFontDatabase.SystemFont.FixedFont)
        )
        self.figures.setWordWrap(True)
        if refusal:
            self.figures.setStyleSheet("color: #c0392b")
        self._layout.addWidget(self.figures)
        buttons = QtWidgets.QDialogButtonBox(
            QtWidgets.QDialogButtonBox.StandardButton.Close, parent=self
        )
        buttons.rejected.connect(self.close)
        save = buttons.addButton("Save PNG…", QtWidgets.QDialogButtonBox.ButtonRole.ActionRole)
        save.clicked.connect(lambda: self.save_png())
        self._layout.addWidget(buttons)
        self.resize(*size)

    def save_png(self, path: str | None = None) -> bool:
        """The dialog as a picture (plots and figures) at ``path``, asked for when None."""
        if path is None:
            path, _ = QtWidgets.QFileDialog.getSaveFileName(
                self, f"Save {self.windowTitle()}", self.picture_name, "PNG (*.png)"
            )
            if not path:
                return False
        if self.grab().save(path):
            return True
        QtWidgets.QMessageBox.warning(self, "Save PNG", f"Cannot write {path}")
        return False
