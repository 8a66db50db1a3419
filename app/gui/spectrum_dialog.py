"""Where in frequency a range's signal is: the amplitude spectral density of the accelerometer,
the gyroscope and the compass, log-log, each axis's noise floor dashed and its lines marked, and
the figures (``imuscope.core.analysis.spectrum``); a second page shows how it changes along the range
(spectrograms, the three axes' power together)."""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from pyqtgraph.Qt import QtCore

from imuscope.app.gui.analysis_dialog import AXIS_COLOURS, AnalysisDialog
from imuscope.core.analysis.spectrum import NAMES, SpectrumReport, report_lines

SPECTROGRAM_DECADES = 4  # colour range below the brightest cell: deeper is the floor's noise


class SpectrumDialog(AnalysisDialog):
    picture_name = "spectrum.png"

    def __init__(
        self, report: SpectrumReport, title: str, parent=None, spectrograms: dict | None = None
    ):
        summary = (
            f"{report.duration_s:.1f} s, {report.samples:,} samples at {1e3 * report.sample_interval_s:.3g} ms, "
            f"resolution {report.resolution_hz:.3g} Hz"
        )
        super().__init__(f"Spectrum — {title}", summary, parent)
        self.report = report
        self.tabs, row = self.add_page(None, "Spectrum")
        for sensor, spectrum in report.sensors.items():
            plot = self.add_log_plot(
                sensor,
                f"{NAMES[sensor].capitalize()}: amplitude spectral density",
                "frequency (Hz)",
                f"ASD ({spectrum.unit}/√Hz)",
                into=row,
            )
            shown = spectrum.freq_hz > 0  # no 0 Hz on a log axis
            freq = spectrum.freq_hz[shown]
            for i, (axis, colour) in enumerate(AXIS_COLOURS):
                plot.plot(freq, spectrum.asd[shown, i], pen=pg.mkPen(colour, width=1.5), name=axis)
                plot.plot(
                    freq[[0, -1]],
                    [spectrum.floor[i]] * 2,
                    pen=pg.mkPen(colour, width=1, style=QtCore.Qt.PenStyle.DashLine),
                )
                lines = spectrum.lines[axis]
                if lines:
                    at = np.array([line.freq_hz for line in lines])
                    plot.plot(
                        at,
                        np.interp(at, freq, spectrum.asd[shown, i]),
                        pen=None,
                        symbol="t",
                        symbolBrush=colour,
                        symbolPen=None,
                        symbolSize=9,
                    )
        self.spectrograms: dict = {}  # sensor → (Spectrogram, its ImageItem)
        if spectrograms:
            self._add_spectrograms(spectrograms)
        self.finish(
            "\n".join(report_lines(report)),
            None if report.sensors else "No sensor gave a spectrum.",
            size=(1300, 620),
        )

    def _add_spectrograms(self, spectrograms: dict) -> None:
        _, row = self.add_page(self.tabs, "Spectrogram")
        for sensor, result in spectrograms.items():
            plot = pg.PlotWidget(
                title=f"{NAMES[sensor].capitalize()}: log₁₀ ASD ({result.unit}/√Hz)"
            )
            plot.setLabel("bottom", "time (s)")
            plot.setLabel("left", "frequency (Hz)")
            level = np.log10(np.maximum(result.asd, 1e-300))
            top = float(level.max())
            image = pg.ImageItem(level)
            bar = pg.ColorBarItem(
                values=(top - SPECTROGRAM_DECADES, top),
                colorMap=pg.colormap.get("viridis"),
                interactive=False,
                width=12,
            )
            dt = float(result.time_s[1] - result.time_s[0]) if len(result.time_s) > 1 else 1.0
            df = float(result.freq_hz[1] - result.freq_hz[0])
            # each cell centred on its segment's time and its bin's frequency
            image.setRect(
                QtCore.QRectF(
                    float(result.time_s[0]) - dt / 2,
                    -df / 2,
                    dt * len(result.time_s),
                    df * len(result.freq_hz),
                )
            )
            plot.addItem(image)
            bar.setImageItem(
                image, insert_in=plot.getPlotItem()
            )  # the colours' scale beside the plot
            self.spectrograms[sensor] = (result, image)
            row.addWidget(plot)
