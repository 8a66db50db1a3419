"""The noise of a still stretch: its Allan deviation curves, log-log, and the figures read off
them (``imuscope.core.analysis.allan``), or why the stretch cannot give them."""

from __future__ import annotations

import pyqtgraph as pg

from imuscope.app.gui.analysis_dialog import AXIS_COLOURS, AnalysisDialog
from imuscope.core.analysis.allan import figure_lines

SENSORS = (("gyro", "Gyroscope"), ("acc", "Accelerometer"))


class NoiseDialog(AnalysisDialog):
    picture_name = "allan-deviation.png"

    def __init__(self, report: dict, title: str, parent=None):
        summary = (
            f"{report['duration_s']:.1f} s, {report['samples']:,} samples at "
            f"{1e3 * report['sample_interval_s']:.3g} ms, still {100 * report['still_fraction']:.0f} %"
        )
        super().__init__(f"Noise — {title}", summary, parent)
        self.report = report
        for sensor, name in SENSORS:
            curve = report["curves"][sensor]
            plot = self.add_log_plot(
                sensor, f"{name}: Allan deviation", "τ (s)", f"σ ({curve.unit})"
            )
            for i, (axis, colour) in enumerate(AXIS_COLOURS):
                plot.plot(curve.tau_s, curve.adev[:, i], pen=pg.mkPen(colour, width=2), name=axis)
        reason = report.get("reason")
        self.finish(
            "\n".join(figure_lines(report)), f"Not noise figures: {reason}" if reason else None
        )
