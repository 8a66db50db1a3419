"""Compass latency wizard: guided rotations about each axis, then the residual-versus-lag plot.

The user turns the device about x, then y, then z (ideally in a jig that keeps the sensor on
the axis); the wizard shows how far it has turned about each axis (from the gyro) and, once
every axis has turned enough or the time is up, runs ``imuscope.core.calibration.latency`` and plots the
residual linear acceleration against the lag with the chosen lag marked.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6 import QtWidgets

from imuscope.app.wizards.common import WizardBase, set_coloured, status_label
from imuscope.core.calibration.latency import estimate_latency
from imuscope.core.samples import SampleBlock

TURN_PER_AXIS_DEG = 360.0  # accumulated |rotation| wanted about each axis


class LatencyWizard(WizardBase):
    def __init__(self, parent, feed, device=None, serial=None, duration_s: float = 20.0):
        super().__init__(parent, "Compass latency", feed, device, serial)
        self.duration_s = float(duration_s)
        self.blocks: list[SampleBlock] = []
        self.turned_deg = np.zeros(3)
        self.result = None
        self.state = "idle"
        self._build()

    def _build(self) -> None:
        layout = QtWidgets.QVBoxLayout(self)
        self.instruction = status_label(
            "Turn the device about one axis at a time — x, then y, then z — back and "
            "forth, keeping the sensor on the axis (no swinging). Press Start."
        )
        layout.addWidget(self.instruction)
        form = QtWidgets.QFormLayout()
        self.axis_bars = []
        for axis in "xyz":
            bar = QtWidgets.QProgressBar(minimum=0, maximum=int(TURN_PER_AXIS_DEG))
            bar.setFormat("%v°")
            self.axis_bars.append(bar)
            form.addRow(f"Turned about {axis}", bar)
        self.time_bar = QtWidgets.QProgressBar(minimum=0, maximum=1000)
        form.addRow("Capture", self.time_bar)
        layout.addLayout(form)
        self.plot = pg.PlotWidget(title="Residual linear acceleration vs compass lag")
        self.plot.setLabel("bottom", "lag", units="samples")
        self.plot.setLabel("left", "residual", units="m/s²")
        self.plot.showGrid(x=True, y=True, alpha=0.3)
        self.curve = self.plot.plot(
            [], [], pen=pg.mkPen("#3daee9", width=2), symbol="o", symbolSize=5
        )
        self.lag_line = pg.InfiniteLine(angle=90, movable=False, pen=pg.mkPen("#e67e22", width=2))
        self.lag_line.setVisible(False)
        self.plot.addItem(self.lag_line)
        layout.addWidget(self.plot, 1)
        self.status = status_label("")
        layout.addWidget(self.status)
        self.start_button, self.finish_button, self.save_button, self.close_button = (
            self.add_buttons(
                layout,
                [
                    ("Start", self.start),
                    ("Estimate now", self.finish),
                    ("Save to profile", self.save),
                    ("Close", self.reject),
                ],
            )
        )
        self.finish_button.setEnabled(False)
        self.save_button.setEnabled(False)
        self.resize(640, 560)

    def start(self) -> None:
        self.blocks, self.turned_deg, self.result = [], np.zeros(3), None
        self.state = "capturing"
        self.feed.restart()
        self.save_button.setEnabled(False)
        self.finish_button.setEnabled(True)
        self.start_button.setText("Start again")
        self.curve.setData([], [])
        self.lag_line.setVisible(False)
        set_coloured(self.status, "Turn about x…", None)
        self.timer.start()

    def tick(self) -> None:
        if self.state != "capturing":
            self.timer.stop()
            return
        block = self.keep_new(self.blocks, self.feed.pull())
        if len(block) > 1 and block.has_sensor("gyro"):
            rates = np.where(block.gyro_valid[:, None], block.gyro_dps, 0.0)
            self.turned_deg += np.sum(np.abs(rates) * block.dt_s()[:, None], axis=0)
        for bar, turned in zip(self.axis_bars, self.turned_deg):
            bar.setValue(int(min(turned, TURN_PER_AXIS_DEG)))
        pending = [
            axis for axis, turned in zip("xyz", self.turned_deg) if turned < TURN_PER_AXIS_DEG
        ]
        elapsed = (self.blocks[-1].time_s[-1] - self.blocks[0].time_s[0]) if self.blocks else 0.0
        self.time_bar.setValue(int(min(1.0, elapsed / self.duration_s) * 1000))
        if pending:
            self.status.setText(f"Turn about {pending[0]}…")
        if (
            (not pending and elapsed >= self.duration_s)
            or elapsed >= 3 * self.duration_s
            or self.feed.exhausted
        ):
            self.finish()

    def finish(self) -> None:
        self.timer.stop()
        self.finish_button.setEnabled(False)
        if not self.blocks:
            self.state = "refused"
            set_coloured(self.status, "Refused — no samples arrived.", False)
            return
        self.result = estimate_latency(SampleBlock.concat(self.blocks))
        curve = (
            np.array(self.result.residual_by_lag)
            if self.result.residual_by_lag
            else np.zeros((0, 2))
        )
        if len(curve):
            self.curve.setData(curve[:, 0], curve[:, 1])
        if self.result.latency_samples is not None:
            self.lag_line.setValue(self.result.latency_samples)
            self.lag_line.setVisible(True)
        if not self.result.accepted:
            self.state = "refused"
            set_coloured(self.status, f"Refused — {self.result.reason}.", False)
            return
        self.state = "done"
        cross = (
            f"; rate correlation says {self.result.crosscheck_samples:.1f}"
            if self.result.crosscheck_samples is not None
            else ""
        )
        set_coloured(
            self.status,
            f"Compass latency {self.result.latency_samples:.2f} samples = "
            f"{self.result.latency_ms:.1f} ms{cross}.",
            True,
        )
        self.save_button.setEnabled(True)

    def save(self) -> bool:
        return self.save_result("set_latency")
