"""Device → Information…, Profile…, a calibration file dropped on the window, and the
calibration wizards: what the device (or the log's device) knows and the calibrations it keeps.

A part of the window (``imuscope.app.gui.session``). A calibration saved into the profile of the live
device is put in force at once, as a replug would (device corrections, live pipeline, recording
headers: a recording in progress goes on in its next file).
"""

from __future__ import annotations

from pathlib import Path

from pyqtgraph.Qt import QtCore, QtWidgets

from imuscope.app.gui.actions import make_action

WIZARDS = (
    ("Compass calibration…", "open_compass_wizard"),
    ("Gyro calibration…", "open_gyro_wizard"),
    ("Accelerometer calibration…", "open_accelerometer_wizard"),
    ("Compass latency…", "open_latency_wizard"),
)


class DeviceToolsPart(QtCore.QObject):
    """Information, the profile, calibration imports and the wizards (``wizard_actions``)."""

    def __init__(self, session, parent_widget, live_view, live_compare):
        """``live_view``, ``live_compare``: what Information… describes of the live processing."""
        super().__init__(parent_widget)
        self.session, self.live_view, self.live_compare = session, live_view, live_compare
        self.information_action = make_action(
            parent_widget,
            "Information…",
            self.show_information,
            "Ctrl+I",
            tip="What the device says about itself, or the loaded log's header",
        )
        self.profile_action = make_action(
            parent_widget,
            "Profile…",
            self.show_profile,
            tip="The calibrations put in force on every attach: import a calibration "
            "file, forget one",
        )
        self.wizard_actions = self._wizard_actions(parent_widget)

    def _wizard_actions(self, owner) -> list:
        """Calibration wizards from imuscope.app.wizards; disabled (with the reason) when not importable."""
        try:
            import imuscope.app.wizards as wizards
        except Exception as exc:  # a broken install (a missing Qt module) must not stop the window
            wizards, reason = None, f"calibration wizards unavailable: {exc}"
        actions = []
        for label, name in WIZARDS:
            function = getattr(wizards, name, None) if wizards is not None else None
            action = make_action(
                owner, label, (lambda checked=False, f=function: self.open_wizard(f))
            )
            if function is None:
                action.setEnabled(False)
                action.setToolTip(
                    reason if wizards is None else f"{name} is not in imuscope.app.wizards"
                )
            actions.append(action)
        return actions

    def show_information(self) -> QtWidgets.QDialog | None:
        """Device → Information…: the live device's facts (refreshed) or the loaded log's header."""
        from imuscope.app.gui.info_dialog import InfoDialog, live_information, log_information

        live, loaded = self.session.live, self.session.loaded
        if self.session.mode == "live" and live is not None:
            name = live.device.info.serial or live.url
            self.info_dialog = InfoDialog(
                f"Device {name}",
                lambda: live_information(
                    live, self.live_view.pipeline, self.live_compare.comparison
                ),
                live=True,
                parent=self.session.dialog_parent,
            )
        elif loaded is not None:
            self.info_dialog = InfoDialog(
                f"Log {loaded.path.name}",
                lambda: log_information(loaded),
                live=False,
                parent=self.session.dialog_parent,
            )
        else:
            self.session.banner.show_message(
                "No device connected and no log loaded: nothing to describe.", "warning"
            )
            return None
        self.info_dialog.show()
        return self.info_dialog

    def show_profile(self) -> QtWidgets.QDialog | None:
        """Device → Profile…: the live device's profile (or that of the device a loaded log names),
        to import a calibration file or forget one; a change is put in force on the live device."""
        from imuscope.app.gui.profile_dialog import ProfileDialog

        if self.session.live is not None:
            serial = self.session.live.attach.profile_serial
        elif self.session.loaded is not None and self.session.loaded.header.get("serial"):
            serial = str(self.session.loaded.header["serial"])
        else:
            self.session.banner.show_message(
                "No device connected and no log naming one: no profile to show.", "warning"
            )
            return None
        self.profile_dialog = ProfileDialog(serial, parent=self.session.dialog_parent)
        self.profile_dialog.profile_saved.connect(self.on_profile_saved)
        self.profile_dialog.show()
        return self.profile_dialog

    def import_calibration_file(self, path, confirm: bool = True) -> str | None:
        """A calibration file dropped on the window (``imuscope calibrate --out``'s, another
        tool's compass correction): into the profile of the live device, or of the device a
        loaded log names, after asking; put in force at once. Its kind, or None."""
        from imuscope.core.errors import LogFormatError
        from imuscope.core.calibration.profile_changes import import_calibration
        from imuscope.core.calibration.profiles import load_profile, save_profile

        if self.session.live is not None:
            serial = self.session.live.attach.profile_serial
        elif self.session.loaded is not None and self.session.loaded.header.get("serial"):
            serial = str(self.session.loaded.header["serial"])
        else:
            self.session.banner.show_message(
                f"{Path(path).name} is a calibration: connect the device it is for, then drop "
                "it again (or: imuscope profile SERIAL --import FILE)",
                "warning",
            )
            return None
        profile = load_profile(serial)
        try:
            kind = import_calibration(profile, path)
        except LogFormatError as exc:
            self.session.banner.show_message(f"Not imported: {exc}", "error")
            return None
        if confirm:
            answer = QtWidgets.QMessageBox.question(
                self.session.dialog_parent,
                "Import a calibration",
                f"Put the {kind} calibration of {Path(path).name} into the profile of "
                f"{serial}, in place of the one it holds?",
            )
            if answer != QtWidgets.QMessageBox.StandardButton.Yes:
                return None
        try:
            save_profile(profile)
        except OSError as exc:
            self.session.banner.show_message(
                f"Not imported: {profile.path}: {exc.strerror or exc}", "error"
            )
            return None
        self.on_profile_saved(serial)
        if self.session.live is None or self.session.live.attach.profile_serial != serial:
            self.session.status.showMessage(
                f"The {kind} calibration is in the profile of {serial}", 8000
            )
        return kind

    def open_wizard(self, function) -> None:
        if function is None:
            return
        live, loaded = self.session.live, self.session.loaded
        if (
            live is not None
        ):  # saved where the device's profile is loaded from, so it can be put in force
            source, device, header, serial = (
                live.ring,
                live.device,
                None,
                live.attach.profile_serial,
            )
        elif (
            loaded is not None
        ):  # played through replay:// as a device; into the profile of the device that recorded it
            source, device, header = loaded.path, None, loaded.header
            serial = str(loaded.header.get("serial") or "") or None
        else:
            source = device = header = serial = None
        try:
            wizard = function(
                self.session.dialog_parent, source, device=device, serial=serial, header=header
            )
        except Exception as exc:
            self.session.banner.show_message(f"Calibration wizard failed: {exc}", "error")
            return
        saved = getattr(wizard, "profile_saved", None)
        if saved is not None:
            saved.connect(self.on_profile_saved)

    def on_profile_saved(self, serial: str) -> None:
        """A wizard stored a calibration for ``serial`` (or Device → Profile… changed it): if that
        is the live device, put the profile in force now, as a replug would (device corrections,
        live pipeline, recording headers: a recording in progress goes on in its next file)."""
        live = self.session.live
        if live is None or live.attach.profile_serial != serial:
            return
        changed = live.reapply_profile()
        note = (
            "; the recording goes on in a new file with the new calibration"
            if changed and live.recorder is not None
            else ""
        )
        self.session.status.showMessage(
            f"The profile of {serial} is saved and in force{note}", 8000
        )
