"""Where in frequency a range's signal is: the amplitude spectral density of the accelerometer,
the gyroscope and the compass, log-log, each axis's noise floor dashed and its lines marked, and
the figures (``core.spectrum``)."""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from pyqtgraph.Qt import QtCore

from app.gui.analysis_dialog import AXIS_COLOURS, AnalysisDialog
from core.spectrum import NAMES, SpectrumReport, report_lines


class SpectrumDialog(AnalysisDialog):
    picture_name = "spectrum.png"

    def __init__(self, report: SpectrumReport, title: str, parent=None):
        summary = (f"{report.duration_s:.1f} s, {report.samples:,} samples at {1e3 * report.sample_interval_s:.3g} ms, "
                   f"resolution {report.resolution_hz:.3g} Hz")
        super().__init__(f"Spectrum — {title}", summary, parent)
        self.report = report
        for sensor, spectrum in report.sensors.items():
            plot = self.add_log_plot(sensor, f"{NAMES[sensor].capitalize()}: amplitude spectral density",
                                     "frequency (Hz)", f"ASD ({spectrum.unit}/√Hz)")
            shown = spectrum.freq_hz > 0  # no 0 Hz on a log axis
            freq = spectrum.freq_hz[shown]
            for i, (axis, colour) in enumerate(AXIS_COLOURS):
                plot.plot(freq, spectrum.asd[shown, i], pen=pg.mkPen(colour, width=1.5), name=axis)
                plot.plot(freq[[0, -1]], [spectrum.floor[i]] * 2,
                          pen=pg.mkPen(colour, width=1, style=QtCore.Qt.PenStyle.DashLine))
                lines = spectrum.lines[axis]
                if lines:
                    at = np.array([line.freq_hz for line in lines])
                    plot.plot(at, np.interp(at, freq, spectrum.asd[shown, i]), pen=None, symbol="t",
                              symbolBrush=colour, symbolPen=None, symbolSize=9)
        self.finish("\n".join(report_lines(report)), None if report.sensors else "No sensor gave a spectrum.",
                    size=(1300, 620))
