"""The noise of a still stretch: its Allan deviation curves, log-log, and the figures read off
them (``core.allan``), or why the stretch cannot give them."""

from __future__ import annotations

import pyqtgraph as pg
from pyqtgraph.Qt import QtCore, QtGui, QtWidgets

from app.gui.plot_table import X_COLOUR, Y_COLOUR, Z_COLOUR
from core.allan import figure_lines

SENSORS = (("gyro", "Gyroscope"), ("acc", "Accelerometer"))


class NoiseDialog(QtWidgets.QDialog):
    """Non-modal: the window stays usable while it is open."""

    def __init__(self, report: dict, title: str, parent=None):
        super().__init__(parent)
        self.setWindowTitle(f"Noise — {title}")
        self.report = report
        layout = QtWidgets.QVBoxLayout(self)
        reason = report.get("reason")
        summary = (f"{report['duration_s']:.1f} s, {report['samples']:,} samples at "
                   f"{1e3 * report['sample_interval_s']:.3g} ms, still {100 * report['still_fraction']:.0f} %")
        layout.addWidget(QtWidgets.QLabel(summary))
        self.plots: dict[str, pg.PlotWidget] = {}
        row = QtWidgets.QHBoxLayout()
        for sensor, name in SENSORS:
            curve = report["curves"][sensor]
            plot = pg.PlotWidget(title=f"{name}: Allan deviation")
            plot.setLogMode(x=True, y=True)
            plot.showGrid(x=True, y=True, alpha=0.25)
            plot.setLabel("bottom", "τ (s)")
            plot.setLabel("left", f"σ ({curve.unit})")
            plot.getAxis("left").enableAutoSIPrefix(False)  # "(x0.001)" on a log axis reads as a unit change
            plot.addLegend(offset=(-10, 10))
            for i, (axis, colour) in enumerate(zip("xyz", (X_COLOUR, Y_COLOUR, Z_COLOUR))):
                plot.plot(curve.tau_s, curve.adev[:, i], pen=pg.mkPen(colour, width=2), name=axis)
            self.plots[sensor] = plot
            row.addWidget(plot)
        layout.addLayout(row, 1)
        text = f"Not noise figures: {reason}" if reason else "\n".join(figure_lines(report))
        self.figures = QtWidgets.QLabel(text)
        self.figures.setTextInteractionFlags(QtCore.Qt.TextInteractionFlag.TextSelectableByMouse)
        self.figures.setFont(QtGui.QFontDatabase.systemFont(QtGui.QFontDatabase.SystemFont.FixedFont))
        self.figures.setWordWrap(True)
        if reason:
            self.figures.setStyleSheet("color: #c0392b")
        layout.addWidget(self.figures)
        buttons = QtWidgets.QDialogButtonBox(QtWidgets.QDialogButtonBox.StandardButton.Close, parent=self)
        buttons.rejected.connect(self.close)
        save = buttons.addButton("Save PNG…", QtWidgets.QDialogButtonBox.ButtonRole.ActionRole)
        save.clicked.connect(lambda: self.save_png())
        layout.addWidget(buttons)
        self.resize(1000, 620)

    def save_png(self, path: str | None = None) -> bool:
        """The dialog as a picture (curves and figures) at ``path``, asked for when None."""
        if path is None:
            path, _ = QtWidgets.QFileDialog.getSaveFileName(self, "Save the Allan deviation", "allan-deviation.png",
                                                            "PNG (*.png)")
            if not path:
                return False
        if self.grab().save(path):
            return True
        QtWidgets.QMessageBox.warning(self, "Save PNG", f"Cannot write {path}")
        return False
