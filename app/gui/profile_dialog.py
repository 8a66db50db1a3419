"""Device → Profile…: what the device's profile holds (the calibrations put in force on every
attach), with a calibration file imported into it or one calibration forgotten. A change is
saved at once and ``profile_saved`` tells the window, which puts it in force on the live device
as a wizard's result is (``imuscope.core.calibration.profile_changes`` does the work)."""

from __future__ import annotations

from pyqtgraph.Qt import QtCore, QtWidgets

from imuscope.app.gui.info_dialog import InfoDialog
from imuscope.core.errors import LogFormatError
from imuscope.core.calibration.profile_changes import (
    KINDS,
    forget_calibration,
    import_calibration,
    profile_facts,
)
from imuscope.core.calibration.profiles import load_profile, save_profile

CALIBRATION_FILES = "Calibration (*.json);;All files (*)"


class ProfileDialog(InfoDialog):
    profile_saved = QtCore.Signal(str)  # the serial whose profile was changed

    def __init__(self, serial: str, parent=None):
        self.serial = serial
        super().__init__(
            f"Profile of {serial}",
            lambda: profile_facts(load_profile(serial)),
            live=False,
            parent=parent,
        )
        role = QtWidgets.QDialogButtonBox.ButtonRole.ActionRole
        self.buttons.addButton("Import calibration…", role).clicked.connect(
            lambda: self.import_file()
        )
        # a row of their own above Import / Copy / Close, so the dialog stays narrow
        forget_row = QtWidgets.QHBoxLayout()
        self.forget_buttons = {}
        for kind in KINDS:
            button = QtWidgets.QPushButton(f"Forget {kind}")
            button.clicked.connect(lambda checked=False, k=kind: self.forget(k))
            forget_row.addWidget(button)
            self.forget_buttons[kind] = button
        forget_row.addStretch(1)
        self.message = QtWidgets.QLabel("")
        self.message.setWordWrap(True)
        self.layout().insertWidget(1, self.message)
        self.layout().insertLayout(2, forget_row)
        self.tree.expandAll()

    def import_file(self, path: str | None = None) -> str | None:
        """Put a calibration file into the profile (asks for it without ``path``); its kind, or None."""
        if path is None:
            path, _ = QtWidgets.QFileDialog.getOpenFileName(
                self, "Import a calibration", "", CALIBRATION_FILES
            )
            if not path:
                return None
        profile = load_profile(self.serial)
        try:
            kind = import_calibration(profile, path)
            save_profile(profile)
        except (LogFormatError, OSError) as exc:
            self.message.setText(f"Not imported: {exc}")
            return None
        self._changed(f"The {kind} calibration of {path} is in the profile now.")
        return kind

    def forget(self, kind: str, confirm: bool = True) -> bool:
        """Take the ``kind`` calibration out of the profile (after asking); True if it held one."""
        if confirm:
            answer = QtWidgets.QMessageBox.question(
                self,
                f"Forget the {kind} calibration",
                f"Take the {kind} calibration out of the profile of {self.serial}? The device then runs without it.",
            )
            if answer != QtWidgets.QMessageBox.StandardButton.Yes:
                return False
        profile = load_profile(self.serial)
        if not forget_calibration(profile, kind):
            self.message.setText(f"The profile holds no {kind} calibration.")
            return False
        try:
            save_profile(profile)
        except OSError as exc:
            self.message.setText(f"Not saved: {profile.path}: {exc.strerror or exc}")
            return False
        self._changed(f"The {kind} calibration is out of the profile.")
        return True

    def _changed(self, text: str) -> None:
        self.refresh()
        self.tree.expandAll()
        self.message.setText(text)
        self.profile_saved.emit(self.serial)
