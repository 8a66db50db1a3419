"""Gyro calibration wizard: "hold still" with a countdown, a live stillness gauge, the verdict.

Time is the samples' own clock (device time), so a loaded log or a fast simulator runs the
countdown at its own pace. Motion during the capture refuses at once and says why; a still
capture gives offsets (and, when ≥ 60 s, the drift) that are saved to the profile.
"""

from __future__ import annotations

import numpy as np
from PySide6 import QtWidgets

from app.wizards.common import WizardBase, big_label, set_coloured, status_label
from core.calibration.gyro import MIN_DRIFT_DURATION_S, StillnessLimits, calibrate_gyro, check_stillness
from core.samples import SampleBlock

GAUGE_WINDOW_S = 1.0


class GyroWizard(WizardBase):
    def __init__(self, parent, feed, device=None, serial=None, duration_s: float = 10.0):
        super().__init__(parent, "Gyro calibration", feed, device, serial)
        self.limits = StillnessLimits()
        self.duration_s = float(duration_s)
        self.blocks: list[SampleBlock] = []
        self.collected_s = 0.0
        self.result = None
        self.state = "idle"  # idle | capturing | refused | done
        self._build()

    def _build(self) -> None:
        layout = QtWidgets.QVBoxLayout(self)
        layout.addWidget(status_label("Put the device down on a steady surface and do not touch it. "
                                      "Press Start and hold still until the countdown ends. "
                                      f"Captures of {MIN_DRIFT_DURATION_S:.0f} s or more also measure the drift."))
        row = QtWidgets.QHBoxLayout()
        row.addWidget(QtWidgets.QLabel("Duration"))
        self.duration_box = QtWidgets.QDoubleSpinBox(minimum=2.0, maximum=3600.0, decimals=0, suffix=" s")
        self.duration_box.setValue(self.duration_s)
        row.addWidget(self.duration_box)
        row.addStretch(1)
        layout.addLayout(row)
        self.countdown = big_label("Ready", 6)
        layout.addWidget(self.countdown)
        self.progress = QtWidgets.QProgressBar(minimum=0, maximum=1000)
        self.progress.setFormat("%p %")
        layout.addWidget(self.progress)
        form = QtWidgets.QFormLayout()
        self.rate_gauge = QtWidgets.QProgressBar(minimum=0, maximum=100)
        self.rate_gauge.setFormat("%v % of the limit")
        form.addRow(f"Rotation (limit {self.limits.max_rate_dev_dps:g} °/s)", self.rate_gauge)
        self.acc_gauge = QtWidgets.QProgressBar(minimum=0, maximum=100)
        self.acc_gauge.setFormat("%v % of the limit")
        form.addRow(f"Shake (limit {self.limits.max_acc_norm_dev_g * 1000:.0f} mg)", self.acc_gauge)
        layout.addLayout(form)
        self.offsets_label = self.add_status_result_and_buttons(layout)
        self.resize(520, 360)

    def start(self) -> None:
        self.duration_s = float(self.duration_box.value())
        self.blocks, self.collected_s, self.result = [], 0.0, None
        self.state = "capturing"
        self.feed.restart()
        self.save_button.setEnabled(False)
        self.start_button.setText("Start again")
        set_coloured(self.status, "Hold still…", None)
        self.offsets_label.setText("")
        self.timer.start()

    def _collected(self) -> SampleBlock:
        return SampleBlock.concat(self.blocks)

    def tick(self) -> None:
        if not self.pull_while_capturing(self.blocks, self._refuse):
            return
        first = self.blocks[0].time_s[0]
        last = self.blocks[-1].time_s[-1]
        self.collected_s = float(last - first)
        recent = SampleBlock.concat(self.blocks).slice_time(last - GAUGE_WINDOW_S, None) if self.collected_s > 0.3 else None
        if recent is not None and len(recent) > 10:
            report = check_stillness(recent, self.limits)
            self.rate_gauge.setValue(int(min(100, report.max_rate_dev_dps / self.limits.max_rate_dev_dps * 100)))
            if report.max_acc_norm_dev_g is not None:
                self.acc_gauge.setValue(int(min(100, report.max_acc_norm_dev_g / self.limits.max_acc_norm_dev_g * 100)))
            if not report.still:
                self._refuse(report.reason)
                return
        left = max(self.duration_s - self.collected_s, 0.0)
        self.countdown.setText(f"Hold still: {left:.1f} s")
        self.progress.setValue(int(min(1.0, self.collected_s / self.duration_s) * 1000))
        if self.collected_s >= self.duration_s or self.feed.exhausted:
            self._finish()

    def _refuse(self, reason: str) -> None:
        self.timer.stop()
        self.state = "refused"
        self.countdown.setText("Refused")
        set_coloured(self.status, f"Refused — {reason}. Put the device down and start again.", False)
        self.save_button.setEnabled(False)

    def _finish(self) -> None:
        self.timer.stop()
        block = self._collected()
        block = block.slice_time(block.time_s[0], block.time_s[0] + self.duration_s + 1e-9)
        self.result = calibrate_gyro(block, self.limits)
        if not self.result.accepted:
            self._refuse(self.result.reason)
            return
        self.state = "done"
        self.countdown.setText("Done")
        self.progress.setValue(1000)
        offsets = np.array(self.result.offsets_dps)
        sigma = np.array(self.result.offsets_sigma_dps)
        text = "Offsets: " + ", ".join(f"{a} {o:+.4f} ± {s:.4f} °/s" for a, o, s in zip("xyz", offsets, sigma))
        if self.result.drift_dps_per_s is not None:
            text += "<br>Bias drift: " + ", ".join(f"{a} {d:+.2e}" for a, d in zip("xyz", self.result.drift_dps_per_s))
            text += " °/s per s"
        self.offsets_label.setText(text)
        set_coloured(self.status, "Still capture accepted.", True)
        self.save_button.setEnabled(True)

    def save(self) -> bool:
        return self.save_result("set_gyro")
