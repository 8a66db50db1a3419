"""Gyro calibration wizard: "hold still" with a countdown, a live stillness gauge, the verdict.

Time is the samples' own clock (device time), so a loaded log or a fast simulator runs the
countdown at its own pace. Motion during the capture refuses at once and says why; a still
capture gives offsets (and, when ≥ 60 s, the drift) that are saved to the profile.

A simulator cannot be put down: when it plays a moving scenario the wizard offers to switch it
to ``rest`` for the capture (and back afterwards). A loaded log cannot be put down either: the
wizard says where it holds still and offers to calibrate from that stretch.
"""

from __future__ import annotations

import numpy as np
from PySide6 import QtWidgets

from imuscope.app.wizards.common import WizardBase, big_label, set_coloured, status_label
from imuscope.core.calibration.gyro import (
    MIN_DRIFT_DURATION_S,
    MIN_STILL_DURATION_S,
    StillnessLimits,
    calibrate_gyro,
    check_stillness,
    still_stretches,
)
from imuscope.core.samples import SampleBlock

GAUGE_WINDOW_S = 1.0
JUDGE_STEP_S = (
    0.25  # stillness judged over the last GAUGE_WINDOW_S at every step of this much device time
)
SETTLE_S = 0.3  # after switching the simulator to rest: samples of the switch itself are left out
MAX_STRETCHES_SHOWN = 4


def stretch_text(stretches) -> str:
    """ "0.0–3.5 s (3.5 s), 58.5–61.0 s (2.5 s)", in time order."""
    return ", ".join(
        f"{a:.1f}–{b:.1f} s ({b - a:.1f} s)" for a, b in sorted(stretches)[:MAX_STRETCHES_SHOWN]
    )


class GyroWizard(WizardBase):
    def __init__(self, parent, feed, device=None, serial=None, duration_s: float = 10.0):
        super().__init__(parent, "Gyro calibration", feed, device, serial)
        self.limits = StillnessLimits()
        self.duration_s = float(duration_s)
        self.blocks: list[SampleBlock] = []
        self.collected_s = 0.0
        self.result = None
        self.state = "idle"  # idle | capturing | refused | done
        self.window_s: tuple[float, float] | None = (
            None  # a log: the stretch the capture is taken from
        )
        self._settle = False  # the simulator was just switched: drop its first SETTLE_S
        self._keep_from_s: float | None = None
        self._judged_to_s: float | None = None  # device time up to which stillness was judged
        self._scenario_to_restore: str | None = None
        self._build()
        self._offer_a_way_to_hold_still()

    def _build(self) -> None:
        layout = QtWidgets.QVBoxLayout(self)
        layout.addWidget(
            status_label(
                "Put the device down on a steady surface and do not touch it. "
                "Press Start and hold still until the countdown ends. "
                f"Captures of {MIN_DRIFT_DURATION_S:.0f} s or more also measure the drift."
            )
        )
        # what to do when the source cannot be put down (a simulator, a log): filled in later
        self.help_label = status_label("")
        self.help_button = QtWidgets.QPushButton("")
        self.help_button.clicked.connect(self._take_the_offer)
        layout.addWidget(self.help_label)
        layout.addWidget(self.help_button)
        self.help_label.hide()
        self.help_button.hide()
        row = QtWidgets.QHBoxLayout()
        row.addWidget(QtWidgets.QLabel("Duration"))
        self.duration_box = QtWidgets.QDoubleSpinBox(
            minimum=2.0, maximum=3600.0, decimals=0, suffix=" s"
        )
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
        self.resize(600, 480)

    # --- a source that cannot be put down ------------------------------------------------------
    def _simulator(self):
        """The simulated device, when the samples come from one that can switch scenarios."""
        device = self.device
        if device is None or getattr(getattr(device, "info", None), "kind", "") != "sim":
            return None
        return device if hasattr(device, "set_scenario") else None

    def _offer_a_way_to_hold_still(self) -> None:
        """A simulator in motion: offer to switch it to rest. A log: say where it is still."""
        simulator = self._simulator()
        self.stretches = []
        if simulator is not None and simulator.scenario != "rest":
            self.help_label.setText(
                f"This is the simulator, playing “{simulator.scenario}”: it cannot be put down. "
                f"It can be switched to “rest” for the capture (and back afterwards)."
            )
            self.help_button.setText("Put the simulator at rest and start")
        elif self.feed.is_log:
            self.stretches = still_stretches(self.feed.whole_log(), self.limits)
            if not self.stretches:
                self.help_label.setText(
                    f"This log holds still nowhere for {MIN_STILL_DURATION_S:g} s or more: "
                    f"it cannot give gyro offsets."
                )
                self.help_label.show()
                return
            start, stop = self.stretches[0]
            self.help_label.setText(
                f"A log cannot be put down. It holds still at {stretch_text(self.stretches)}."
            )
            self.help_button.setText(f"Use {start:.1f}–{stop:.1f} s")
        else:
            return
        self.help_label.show()
        self.help_button.show()

    def _take_the_offer(self) -> None:
        simulator = self._simulator()
        if simulator is not None and not self.feed.is_log:
            if simulator.scenario != "rest":
                self._scenario_to_restore = simulator.set_scenario("rest")
            self._settle = True
            self.help_button.hide()
            self.help_label.setText("The simulator is at rest for the capture.")
            self.start()
        elif self.stretches:
            start, stop = self.stretches[0]
            self.use_stretch(start, stop)

    def use_stretch(self, start_s: float, stop_s: float) -> None:
        """Calibrate from the log's samples between start_s and stop_s (a still stretch)."""
        self.window_s = (float(start_s), float(stop_s))
        self.duration_box.setValue(min(self.duration_box.value(), max(int(stop_s - start_s), 2)))
        self.start()

    def _restore_scenario(self) -> None:
        simulator = self._simulator()
        if self._scenario_to_restore and simulator is not None:
            simulator.set_scenario(self._scenario_to_restore)
            self.help_label.setText(f"The simulator is back to “{self._scenario_to_restore}”.")
            self._scenario_to_restore = None

    def start(self) -> None:
        self.duration_s = float(self.duration_box.value())
        self.blocks, self.collected_s, self.result = [], 0.0, None
        self._keep_from_s = self._judged_to_s = None
        self.state = "capturing"
        self.feed.restart(None if self.window_s is None else self.window_s[0])
        self.save_button.setEnabled(False)
        self.start_button.setText("Start again")
        set_coloured(self.status, "Hold still…", None)
        self.offsets_label.setText("")
        self.timer.start()

    def _collected(self) -> SampleBlock:
        return SampleBlock.concat(self.blocks)

    def _pull(self) -> bool:
        """One tick's samples into ``self.blocks``, those of the chosen stretch (a log) or after the
        simulator settled at rest; False when there is nothing to judge yet."""
        if self.state != "capturing":
            self.timer.stop()
            return False
        block = self.feed.pull()
        if len(block) and self._settle and self._keep_from_s is None:
            self._keep_from_s = float(block.time_s[0]) + SETTLE_S
        if len(block) and self._keep_from_s is not None:
            block = block.slice_time(self._keep_from_s, None)
        if self.window_s is not None and len(block):
            block = block.slice_time(self.window_s[0], self.window_s[1] + 1e-9)
        self.keep_new(self.blocks, block)
        if not self.blocks:
            if self.feed.exhausted:
                self._refuse(
                    "the log holds no samples"
                    if self.window_s is None
                    else f"the log holds no samples from {self.window_s[0]:.1f} to {self.window_s[1]:.1f} s"
                )
            return False
        return True

    def _stretch_over(self) -> bool:
        return self.window_s is not None and (
            self.feed.exhausted
            or (self.blocks and self.blocks[-1].time_s[-1] >= self.window_s[1] - 0.01)
        )

    def tick(self) -> None:
        if not self._pull():
            return
        first = self.blocks[0].time_s[0]
        last = self.blocks[-1].time_s[-1]
        self.collected_s = float(last - first)
        if self.collected_s > 0.3 and not self._judge(first, last):
            return
        left = max(self.duration_s - self.collected_s, 0.0)
        self.countdown.setText(f"Hold still: {left:.1f} s")
        self.progress.setValue(int(min(1.0, self.collected_s / self.duration_s) * 1000))
        if self.collected_s >= self.duration_s or self.feed.exhausted or self._stretch_over():
            self._finish()

    def _judge(self, first_s: float, last_s: float) -> bool:
        """Stillness over the last GAUGE_WINDOW_S at every JUDGE_STEP_S of the samples' clock
        since the last judged, the gauges set from the newest: whatever a pull holds (40 ms of a
        device, a second of a replayed log), motion is found where it began. False: refused."""
        collected = SampleBlock.concat(self.blocks)
        judged_s = first_s if self._judged_to_s is None else self._judged_to_s
        step = np.floor((judged_s - first_s) / JUDGE_STEP_S) + 1
        steps = first_s + JUDGE_STEP_S * np.arange(step, np.ceil((last_s - first_s) / JUDGE_STEP_S))
        self._judged_to_s = float(last_s)
        for end_s in [*steps.tolist(), float(last_s)]:
            recent = collected.slice_time(end_s - GAUGE_WINDOW_S, end_s + 1e-9)
            if len(recent) <= 10:
                continue
            report = check_stillness(recent, self.limits)
            self.rate_gauge.setValue(
                int(min(100, report.max_rate_dev_dps / self.limits.max_rate_dev_dps * 100))
            )
            if report.max_acc_norm_dev_g is not None:
                self.acc_gauge.setValue(
                    int(min(100, report.max_acc_norm_dev_g / self.limits.max_acc_norm_dev_g * 100))
                )
            if not report.still:
                self._refuse(report.reason)
                return False
        return True

    def _refuse(self, reason: str) -> None:
        self.timer.stop()
        self.state = "refused"
        self.countdown.setText("Refused")
        if self._simulator() is not None and not self.feed.is_log:
            what = "The simulator cannot be put down: switch it to rest with the button above."
            self._restore_scenario()
            self._offer_a_way_to_hold_still()
        elif self.feed.is_log:
            what = (
                f"This log holds still at {stretch_text(self.stretches)}: use that stretch (button above)."
                if self.stretches
                else f"This log holds still nowhere for {MIN_STILL_DURATION_S:g} s."
            )
        else:
            what = "Put the device down and start again."
        set_coloured(self.status, f"Refused — {reason}. {what}", False)
        self.save_button.setEnabled(False)

    def _finish(self) -> None:
        self.timer.stop()
        self._restore_scenario()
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
        text = "Offsets: " + ", ".join(
            f"{a} {o:+.4f} ± {s:.4f} °/s" for a, o, s in zip("xyz", offsets, sigma)
        )
        if self.result.drift_dps_per_s is not None:
            text += "<br>Bias drift: " + ", ".join(
                f"{a} {d:+.2e}" for a, d in zip("xyz", self.result.drift_dps_per_s)
            )
            text += " °/s per s"
        self.offsets_label.setText(text)
        where = (
            f" (the log from {self.window_s[0]:.1f} to {self.window_s[1]:.1f} s)"
            if self.window_s
            else ""
        )
        set_coloured(self.status, f"Still capture accepted{where}.", True)
        self.save_button.setEnabled(True)

    def save(self) -> bool:
        return self.save_result("set_gyro")

    def done(
        self, result: int
    ) -> None:  # closed mid-capture: the simulator goes back to what it played
        self._restore_scenario()
        super().done(result)

    def closeEvent(self, event) -> None:
        self._restore_scenario()
        super().closeEvent(event)
