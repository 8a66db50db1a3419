"""Compass calibration wizard: live 3D point cloud on a sphere, MotionCal's metrics and gate,
raw-versus-corrected views, then save to the profile and apply to the device.

The 3D scene is imuscope.app.wizards.compass_scene (built once; an update only moves and colours points).
Readings are pulled at 25 Hz from the feed; the fit runs at most ``REFIT_HZ`` times a second on
the bounded 650-reading buffer (≈ 30 ms each).
"""

from __future__ import annotations

import time

import numpy as np
from PySide6 import QtCore, QtWidgets

from imuscope.app.wizards.compass_scene import CompassScene
from imuscope.app.wizards.common import (
    BAD,
    GOOD,
    PULL_INTERVAL_MS,
    WizardBase,
    big_label,
    set_coloured,
    status_label,
)
from imuscope.core.calibration.compass import FULL_MAX_GAPS_PCT, HARD_IRON_MAX_GAPS_PCT
from imuscope.core.calibration.compass_capture import CompassCapture
from imuscope.core.calibration.compass_quality import ACCEPT_LIMITS

REFIT_HZ = 4.0
METRIC_LABELS = (
    ("gaps_pct", "Gaps"),
    ("variance_pct", "Variance"),
    ("wobble_pct", "Wobble"),
    ("fit_error_pct", "Fit error"),
)
PARTIAL = "#d68910"  # a hard-iron result: usable, not complete
MODEL_TEXT = {
    "full": "full: hard + soft iron",
    "hard-iron": "hard-iron: offset only (soft iron: {})",
}
INTRO = (
    f"Turn the device slowly through every orientation — roll it over, stand it on each edge. A full "
    f"calibration (hard and soft iron) needs the gaps under {FULL_MAX_GAPS_PCT:g} % — about "
    f"{100 - FULL_MAX_GAPS_PCT:.0f} of the 100 region dots green, a few may stay red — and the other metrics "
    f"under their limits. With gaps under {HARD_IRON_MAX_GAPS_PCT:g} % an offset alone (hard iron) can be "
    f"saved. The verdict below says which you have."
)


def red_dots(counts) -> int:
    """Regions still without a reading (red dots)."""
    return int(np.count_nonzero(np.asarray(counts) == 0))


def gate_text(model: str | None, empty_regions: int, reasons: list) -> tuple[str, str]:
    """The verdict and its colour, agreeing with the dots: (text, colour)."""
    if model == "full":
        if empty_regions:
            return (
                f"Full calibration — save it ({empty_regions} dot{'s' * (empty_regions != 1)} still red: "
                f"optional)"
            ), GOOD
        return "Full calibration — save it", GOOD
    if model == "hard-iron":
        return "Offset only (hard iron) — save it, or keep turning for the soft iron", PARTIAL
    if reasons and "fitted field" in reasons[-1] and "barely rotated" in reasons[0]:
        return "Keep turning: the readings have hardly changed direction yet", BAD
    return "Keep turning", BAD


class CompassWizard(WizardBase):
    def __init__(self, parent, feed, device=None, serial=None, expected_field_gauss=None):
        super().__init__(parent, "Compass calibration", feed, device, serial)
        self.profile_correction = self._profile_correction()
        self.capture = self._new_capture(expected_field_gauss)
        self.result = None
        self._last_fit = 0.0
        self._dirty = False
        self.resize(1100, 700)
        self._build()
        self.timer.start()

    # --- layout ----------------------------------------------------------------------------
    def _build(self) -> None:
        layout = QtWidgets.QHBoxLayout(self)
        self.view = CompassScene()
        layout.addWidget(self.view, 3)

        side = QtWidgets.QVBoxLayout()
        layout.addLayout(side, 2)
        intro = status_label(INTRO)
        side.addWidget(intro)
        legend = status_label(
            "Region dots: <span style='color:#d93333'>●</span> empty, "
            "<span style='color:#f28c1a'>●</span> 1 reading, <span style='color:#f2d933'>●</span> 2, "
            "<span style='color:#33bf4d'>●</span> 3 or more. Blue: readings; magenta: trimmed outliers."
        )
        legend.setTextFormat(QtCore.Qt.TextFormat.RichText)
        side.addWidget(legend)
        view_box = QtWidgets.QHBoxLayout()
        self.raw_button = QtWidgets.QRadioButton("Raw")
        self.corrected_button = QtWidgets.QRadioButton("Corrected")
        self.corrected_button.setChecked(True)
        for button in (self.raw_button, self.corrected_button):
            button.toggled.connect(self._redraw)
            view_box.addWidget(button)
        side.addLayout(view_box)

        form = QtWidgets.QFormLayout()
        self.metric_labels = {}
        for key, title in METRIC_LABELS:
            label = QtWidgets.QLabel("—")
            self.metric_labels[key] = label
            form.addRow(f"{title} (< {ACCEPT_LIMITS[key]:g} %)", label)
        self.points_label = QtWidgets.QLabel("0")
        form.addRow("Readings (buffer / seen)", self.points_label)
        self.stage_label = QtWidgets.QLabel("—")
        form.addRow("Model", self.stage_label)
        self.field_label = QtWidgets.QLabel("—")
        form.addRow("Field strength", self.field_label)
        self.expected_box = QtWidgets.QDoubleSpinBox(
            decimals=4,
            minimum=0.0,
            maximum=1.0,
            singleStep=0.005,
            suffix=" G",
            specialValueText="not set (use fitted)",
        )
        if self.capture.expected_field_gauss:
            self.expected_box.setValue(self.capture.expected_field_gauss)
        self.expected_box.valueChanged.connect(self._on_expected_changed)
        form.addRow("Local field", self.expected_box)
        # or from where the user is: the world magnetic model gives the expected strength
        place = QtWidgets.QHBoxLayout()
        self.latitude_box = QtWidgets.QDoubleSpinBox(
            decimals=2, minimum=-90.0, maximum=90.0, suffix="° N"
        )
        self.longitude_box = QtWidgets.QDoubleSpinBox(
            decimals=2, minimum=-180.0, maximum=180.0, suffix="° E"
        )
        self.model_button = QtWidgets.QPushButton("From model")
        self.model_button.setToolTip(
            "Expected field strength at this latitude/longitude (IGRF-13, degree 3, ±5 %)"
        )
        self.model_button.clicked.connect(self.field_from_model)
        for widget in (self.latitude_box, self.longitude_box, self.model_button):
            place.addWidget(widget)
        form.addRow("Location", place)
        side.addLayout(form)

        self.gate_label = big_label("Keep turning", 4)
        side.addWidget(self.gate_label)
        self.status = status_label("")
        side.addWidget(self.status)
        side.addStretch(1)

        buttons = QtWidgets.QGridLayout()
        self.pause_button = QtWidgets.QPushButton("Pause")
        self.pause_button.setCheckable(True)
        self.pause_button.toggled.connect(self._pause)
        self.reset_button = QtWidgets.QPushButton("Start again")
        self.reset_button.clicked.connect(self.reset)
        self.save_button = QtWidgets.QPushButton("Save to profile")
        self.save_button.clicked.connect(self.save)
        self.apply_button = QtWidgets.QPushButton("Apply to device")
        self.apply_button.setToolTip(
            "Use the calibration on the device now (saving it to the profile is separate)"
        )
        self.apply_button.clicked.connect(self.apply_to_device)
        self.apply_button.setEnabled(False)
        self.export_button = QtWidgets.QPushButton("Export JSON…")
        self.export_button.clicked.connect(self._export_dialog)
        self.close_button = QtWidgets.QPushButton("Close")
        self.close_button.clicked.connect(self.reject)
        for i, button in enumerate(
            (
                self.pause_button,
                self.reset_button,
                self.save_button,
                self.apply_button,
                self.export_button,
                self.close_button,
            )
        ):
            buttons.addWidget(button, i // 2, i % 2)
        side.addLayout(buttons)
        self.save_button.setEnabled(False)
        self.export_button.setEnabled(False)

    # --- data --------------------------------------------------------------------------------
    def tick(self) -> None:
        block = self.feed.pull()
        if len(block):
            if self.capture.add(block):
                self._dirty = True
        now = time.monotonic()
        if self._dirty and (now - self._last_fit >= 1.0 / REFIT_HZ or self.feed.exhausted):
            self._last_fit = now
            self._dirty = False
            self.capture.update()
            self._show_metrics()
            self._redraw()
        if self.feed.exhausted and not self._dirty and self.timer.isActive():
            self.timer.stop()
            if self.capture.readings_seen == 0:
                set_coloured(
                    self.status,
                    "This log has no compass readings: there is nothing to calibrate.",
                    False,
                )
                return
            self.status.setText(
                "End of the log reached." + (" " + self.status.text() if self.status.text() else "")
            )

    def _pause(self, paused: bool) -> None:
        """Pause: no more pulls, and a log's playback holds where it is (a device goes on)."""
        if paused:
            self.timer.stop()
            self.feed.pause()
        else:
            self.feed.resume()
            self.timer.start()

    def process_all(self) -> None:
        """Pull until a loaded log has been played to its end, refitting after each pull as the
        live timer would — for tests and scripts."""
        while not self.feed.exhausted:
            block = self.feed.pull()
            if len(block):
                self.capture.add(block)
                self.capture.update()
            else:
                self.feed.wait(PULL_INTERVAL_MS / 1000.0)
        self._show_metrics()
        self._redraw()

    def field_from_model(self) -> float:
        """Set the expected local field from the latitude/longitude boxes; returns it in gauss."""
        from imuscope.core.calibration.world_field import total_field_gauss

        value = total_field_gauss(self.latitude_box.value(), self.longitude_box.value())
        self.expected_box.setValue(value)  # → _on_expected_changed
        return value

    def _on_expected_changed(self, value: float) -> None:
        self.capture.expected_field_gauss = value if value > 0 else None
        self._dirty = True

    def _profile_correction(self):
        """The device's compass calibration so far (None when it has none or it is unreadable)."""
        from imuscope.core.errors import CalibrationError, LogFormatError

        try:
            return self.load_profile().compass_correction()
        except (
            CalibrationError,
            LogFormatError,
            OSError,
            ValueError,
        ):  # a damaged profile must not stop a new one
            return None

    def _new_capture(self, expected_field_gauss):
        correction = self.profile_correction
        return CompassCapture(
            expected_field_gauss=expected_field_gauss,
            soft_iron=None if correction is None else correction.matrix,
            fallback_offset_gauss=None if correction is None else correction.offset_gauss,
        )

    def reset(self) -> None:
        self.capture = self._new_capture(self.capture.expected_field_gauss)
        self.result = None
        self.feed.restart()
        self.status.setText("")
        self._show_metrics()
        self._redraw()
        if self.pause_button.isChecked():
            self.feed.pause()  # the log played again holds until Pause is released
        else:
            self.timer.start()

    def _show_metrics(self) -> None:
        metrics = self.capture.metrics
        self.points_label.setText(f"{len(self.capture.mag)} / {self.capture.readings_seen}")
        capture = self.capture
        if metrics is None:
            for label in self.metric_labels.values():
                set_coloured(label, "—", None)
            self.gate_label.setText("Keep turning")
            self.gate_label.setStyleSheet(f"color: {BAD};")
            for button in (self.save_button, self.export_button, self.apply_button):
                button.setEnabled(False)
            return
        for key, label in self.metric_labels.items():
            value = getattr(metrics, key)
            if not np.isfinite(value):  # no plausible fit: only the coverage means something
                set_coloured(label, "—", None)
            elif key == "gaps_pct" and FULL_MAX_GAPS_PCT <= value < HARD_IRON_MAX_GAPS_PCT:
                label.setText(f"{value:.1f} %")  # enough for an offset, not for the soft iron
                label.setStyleSheet(f"color: {PARTIAL};")
            else:
                set_coloured(label, f"{value:.1f} %", value < ACCEPT_LIMITS[key])
        fit = capture.fit
        model = capture.model
        source = "profile" if capture.soft_iron is not None else "identity"
        self.stage_label.setText(
            MODEL_TEXT[model].format(source) if model else "— (not enough yet)"
        )
        if capture.plausible:
            set_coloured(self.field_label, f"{fit.fitted_field_gauss:.3f} G fitted", None)
        else:
            set_coloured(
                self.field_label,
                f"{fit.fitted_field_gauss:.3g} G fitted — not the local field, not used",
                False,
            )
        self._offer_corrected_view(capture.plausible)
        text, colour = gate_text(model, red_dots(capture.region_counts()), capture.reasons)
        self.gate_label.setText(text)
        self.gate_label.setStyleSheet(f"color: {colour};")
        accepted = capture.accepted
        self.save_button.setEnabled(accepted)
        self.export_button.setEnabled(accepted)
        self.apply_button.setEnabled(accepted and self.device is not None)

    def _offer_corrected_view(self, plausible: bool) -> None:
        """No corrected view through a fit that is not the local field: show the raw readings
        meanwhile, and go back to the corrected view once the fit is plausible."""
        if not plausible and self.corrected_button.isEnabled():
            self._was_corrected = self.corrected_button.isChecked()
            self.raw_button.setChecked(True)
        elif (
            plausible
            and not self.corrected_button.isEnabled()
            and getattr(self, "_was_corrected", False)
        ):
            self.corrected_button.setEnabled(True)
            self.corrected_button.setChecked(True)
        self.corrected_button.setEnabled(plausible)
        self.corrected_button.setToolTip(
            "" if plausible else "No plausible fit yet: the fitted field is not the local field"
        )

    def _redraw(self, *_args) -> None:
        self.view.draw(self.capture, corrected=self.corrected_button.isChecked())

    # --- results -------------------------------------------------------------------------
    def final_result(self):
        self.result = self.capture.result()
        return self.result

    def _refused(self, result) -> None:
        set_coloured(self.status, "Refused: " + "; ".join(dict.fromkeys(result.reasons)), False)
        for button in (self.save_button, self.export_button, self.apply_button):
            button.setEnabled(False)

    def _model_words(self, result) -> str:
        if result.model == "hard-iron":
            return f"hard-iron (offset only, soft iron from the {result.soft_iron_source})"
        return "full (hard and soft iron)"

    def save(self) -> bool:
        """Check the whole capture (mixed states too); save to the profile only if accepted."""
        result = self.final_result()
        if not result.accepted:
            self._refused(result)
            return False
        profile = self.load_profile()
        profile.set_compass(result.as_json({"serial": self.serial, "source": "compass wizard"}))
        path = self.save_profile(profile)
        if path is None:
            return False
        set_coloured(
            self.status,
            f"Saved, {self._model_words(result)}, to the profile of {self.serial} ({path}).",
            True,
        )
        return True

    def apply_to_device(self) -> bool:
        """Put the calibration of everything seen on the device now; saving is a separate choice."""
        if self.device is None:
            return False
        saved = self.result is not None and self.saved_profile_path is not None
        result = self.result if saved else self.final_result()
        if not result.accepted:
            self._refused(result)
            return False
        from imuscope.core.calibration.compass_formats import to_phidget13

        try:
            self.device.set_compass_correction(to_phidget13(result.correction))
        except NotImplementedError as exc:
            set_coloured(self.status, f"Not applied: {exc}", False)
            return False
        where = "saved in the profile too" if saved else "not saved in the profile: Save to keep it"
        set_coloured(
            self.status,
            f"Applied to the device, {self._model_words(result)} (host-side correction); {where}.",
            True,
        )
        return True

    def export(self, path) -> bool:
        from imuscope.core.calibration.compass_formats import save_calibration

        result = self.final_result()
        if not result.accepted:
            self._refused(result)
            return False
        try:
            save_calibration(
                path, result.as_json({"serial": self.serial, "source": "compass wizard"})
            )
        except OSError as exc:
            set_coloured(
                self.status, f"Not exported: cannot write {path}: {exc.strerror or exc}.", False
            )
            return False
        set_coloured(self.status, f"Exported to {path}.", True)
        return True

    def _export_dialog(self) -> None:
        path, _ = QtWidgets.QFileDialog.getSaveFileName(
            self, "Export compass calibration", "compass-calibration.json", "JSON (*.json)"
        )
        if path:
            self.export(path)
