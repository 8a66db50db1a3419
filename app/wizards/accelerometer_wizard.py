"""Accelerometer calibration wizard: the six faces light up as the board is held still on each,
then offsets and gains with the fit's residual, saved to the profile.

Time is the samples' own clock, so a loaded log or a fast simulator runs at its own pace. The
still holds are found as ``imuscope.core.calibration.accelerometer`` finds them (twice a second over what
has been collected); the fit is made once every face has pointed up, and again with each new
orientation, so a tilted hold added at the end is used as a check.
"""

from __future__ import annotations

import numpy as np
from PySide6 import QtWidgets

from imuscope.app.wizards.common import (
    BAD,
    GOOD,
    NEUTRAL,
    WizardBase,
    big_label,
    set_coloured,
    status_label,
)
from imuscope.core.calibration.accelerometer import (
    MIN_AXIS_G,
    MIN_HOLD_S,
    calibrate_accelerometer,
    still_orientations,
)
from imuscope.core.samples import SampleBlock

FACES = (
    ("z up (flat)", 2, 1),
    ("z down (upside down)", 2, -1),
    ("x up", 0, 1),
    ("x down", 0, -1),
    ("y up", 1, 1),
    ("y down", 1, -1),
)
REFIT_EVERY_S = 0.5  # device time between searches for holds
MAX_CAPTURE_S = 600.0  # a capture left running this long stops: the holds are in the first minutes


def faces_seen(points_g: np.ndarray) -> list[bool]:
    """For each of FACES, whether a still orientation had that axis pointing up or down."""
    return [
        bool(len(points_g)) and bool(np.any(sign * points_g[:, axis] >= MIN_AXIS_G))
        for _, axis, sign in FACES
    ]


class AccelerometerWizard(WizardBase):
    def __init__(self, parent, feed, device=None, serial=None):
        super().__init__(parent, "Accelerometer calibration", feed, device, serial)
        self.blocks: list[SampleBlock] = []
        self.result = None
        self.state = "idle"  # idle | capturing | done
        self._searched_to_s = None
        self._orientations = 0
        self._build()

    def _build(self) -> None:
        layout = QtWidgets.QVBoxLayout(self)
        layout.addWidget(
            status_label(
                f"Press Start, then hold the device still for {MIN_HOLD_S + 1:g} s or more on each of its six faces, "
                "in any order, turning it gently between holds. Each face lights up once captured. A hold or two "
                "at a tilt between faces checks the fit."
            )
        )
        grid = QtWidgets.QGridLayout()
        self.face_labels = []
        for i, (name, _, _) in enumerate(FACES):
            label = QtWidgets.QLabel(f"● {name}")
            set_coloured(label, f"● {name}", None)
            grid.addWidget(label, i // 2, i % 2)
            self.face_labels.append(label)
        layout.addLayout(grid)
        self.verdict = big_label("Ready", 4)
        layout.addWidget(self.verdict)
        self.figures = self.add_status_result_and_buttons(layout)
        self.resize(520, 340)

    def start(self) -> None:
        self.blocks, self.result, self._searched_to_s, self._orientations = [], None, None, 0
        self.state = "capturing"
        self.feed.restart()
        self.save_button.setEnabled(False)
        self.start_button.setText("Start again")
        self.verdict.setText("Hold it still on a face…")
        set_coloured(self.status, "", None)
        self.figures.setText("")
        for label, (name, _, _) in zip(self.face_labels, FACES):
            set_coloured(label, f"● {name}", None)
        self.timer.start()

    def tick(self) -> None:
        if not self.pull_while_capturing(self.blocks, self._stop):
            return
        last = float(self.blocks[-1].time_s[-1])
        if (
            self._searched_to_s is None
            or last - self._searched_to_s >= REFIT_EVERY_S
            or self.feed.exhausted
        ):
            self._searched_to_s = last
            self._search(SampleBlock.concat(self.blocks))
        if self.state == "capturing" and (
            self.feed.exhausted or last - self.blocks[0].time_s[0] > MAX_CAPTURE_S
        ):
            self._stop(
                "the capture ended before every face was held still" if self.result is None else ""
            )

    def _search(self, block: SampleBlock) -> None:
        points, holds = still_orientations(block)
        seen = faces_seen(points)
        for label, (name, _, _), done in zip(self.face_labels, FACES, seen):
            set_coloured(label, f"{'✔' if done else '●'} {name}", True if done else None)
        self.status.setText(
            f"{len(points)} still orientation{'s' * (len(points) != 1)} from {holds} hold"
            f"{'s' * (holds != 1)}; {sum(seen)} of 6 faces"
        )
        if all(seen) and len(points) != self._orientations:
            self._orientations = len(points)
            self.result = calibrate_accelerometer(block)
            self._show_result()

    def _show_result(self) -> None:
        result = self.result
        if result.offset_g is not None:
            check = (
                f"{result.residual_mg:.2f} mg RMS over {result.redundancy} more orientation"
                f"{'s' * (result.redundancy != 1)} than the 6 unknowns"
                if result.redundancy
                else "no check yet: hold it at a tilt too"
            )
            self.figures.setText(
                "Offsets: "
                + ", ".join(f"{a} {1e3 * o:+.2f} mg" for a, o in zip("xyz", result.offset_g))
                + "<br>Gains: "
                + ", ".join(f"{a} {g:.5f}" for a, g in zip("xyz", result.gain))
                + f"<br>Residual: {check}"
            )
        if result.accepted:
            self.state = (
                "done" if result.redundancy else "capturing"
            )  # without a check, keep looking
            self.verdict.setText(
                "Done" if result.redundancy else "Good — hold it at a tilt to check"
            )
            self.verdict.setStyleSheet(f"color: {GOOD if result.redundancy else NEUTRAL};")
            self.save_button.setEnabled(True)
            if self.state == "done":
                self.timer.stop()
        else:
            self.verdict.setText("Not yet")
            self.verdict.setStyleSheet(f"color: {BAD};")
            set_coloured(self.status, result.reason, False)
            self.save_button.setEnabled(False)

    def _stop(self, reason: str) -> None:
        self.timer.stop()
        if self.result is not None and self.result.accepted:
            self.state = "done"
            return
        self.state = "refused"
        self.verdict.setText("Refused")
        set_coloured(self.status, f"Refused — {reason}.", False)

    def save(self) -> bool:
        return self.save_result("set_accelerometer")
