"""Device → Profile…: the live device's profile shown, a calibration file imported into it and put
in force on the device at once, one forgotten, and the refusals said in the dialog."""

from __future__ import annotations

import json

import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")

from imuscope.core.calibration.profiles import load_profile  # noqa: E402

REST_URL = "sim://?scenario=rest&realtime=1&seed=8"


def _host_gyro_offsets(window):
    return window.live.device.info.calibration.get("host", {}).get("gyro_offsets_dps")


def test_an_imported_calibration_is_in_force_at_once_and_a_forgotten_one_is_gone(
    make_window, qtbot, tmp_path
):
    window = make_window(device_url=REST_URL)
    qtbot.waitUntil(lambda: window.live.ring.total_samples > 50, timeout=20000)
    dialog = window.device_tools.show_profile()
    assert (
        dialog.windowTitle() == "Profile of SIM-1056" and dialog.value("gyro") == "not calibrated"
    )
    offsets = [0.25, -0.5, 0.125]
    calibration = tmp_path / "gyro.json"
    calibration.write_text(
        json.dumps({"accepted": True, "offsets_dps": offsets, "offsets_sigma_dps": [0.01] * 3})
    )
    assert dialog.import_file(str(calibration)) == "gyro"
    assert (
        dialog.value("gyro", "offsets_dps") == "[0.25, -0.5, 0.125]"
        and "is in the profile now" in dialog.message.text()
    )
    assert load_profile("SIM-1056")["gyro_offsets_dps"] == offsets  # saved
    qtbot.waitUntil(
        lambda: _host_gyro_offsets(window) == offsets, timeout=10000
    )  # and in force on the device
    assert "The profile of SIM-1056 is saved and in force" in window.statusBar().currentMessage()

    assert dialog.forget("gyro", confirm=False)
    assert (
        dialog.value("gyro") == "not calibrated"
        and load_profile("SIM-1056")["gyro_offsets_dps"] is None
    )
    qtbot.waitUntil(lambda: _host_gyro_offsets(window) in (None, [0.0, 0.0, 0.0]), timeout=10000)
    assert (
        not dialog.forget("latency", confirm=False)
        and "holds no latency calibration" in dialog.message.text()
    )


def test_a_refused_calibration_is_not_imported_and_the_dialog_says_why(
    make_window, qtbot, tmp_path
):
    window = make_window(device_url=REST_URL)
    dialog = window.device_tools.show_profile()
    refused = tmp_path / "refused.json"
    refused.write_text(
        json.dumps({"accepted": False, "reason": "the board moved", "offsets_dps": [1, 2, 3]})
    )
    assert dialog.import_file(str(refused)) is None
    assert "Not imported" in dialog.message.text() and "the board moved" in dialog.message.text()
    assert dialog.value("gyro") == "not calibrated"


def test_without_a_device_or_a_serial_there_is_no_profile_to_show(make_window):
    window = make_window(start_live=False)
    assert (
        window.device_tools.show_profile() is None and "no profile to show" in window.banner.text()
    )


def test_a_calibration_file_dropped_on_the_window_goes_into_the_profile_after_asking(
    make_window, qtbot, tmp_path, monkeypatch
):
    from pyqtgraph.Qt import QtWidgets

    window = make_window(device_url=REST_URL)
    qtbot.waitUntil(lambda: window.live.ring.total_samples > 50, timeout=20000)
    offsets = [0.125, 0.25, -0.375]
    calibration = tmp_path / "gyro.json"
    calibration.write_text(json.dumps({"accepted": True, "offsets_dps": offsets}))
    asked = []

    def answer(parent, title, text, *rest):
        asked.append(text)
        return (
            QtWidgets.QMessageBox.StandardButton.No
            if len(asked) == 1
            else QtWidgets.QMessageBox.StandardButton.Yes
        )

    monkeypatch.setattr(QtWidgets.QMessageBox, "question", staticmethod(answer))
    window.open_paths([str(calibration)])  # as a drop: the first answer is No
    assert "the gyro calibration of gyro.json into the profile of SIM-1056" in asked[0]
    assert load_profile("SIM-1056")["gyro_offsets_dps"] is None and window.mode == "live"
    window.open_paths([str(calibration)])  # Yes
    assert load_profile("SIM-1056")["gyro_offsets_dps"] == offsets
    qtbot.waitUntil(
        lambda: _host_gyro_offsets(window) == offsets, timeout=10000
    )  # in force at once
    assert window.mode == "live"  # no log was opened

    refused = tmp_path / "refused.json"
    refused.write_text(
        json.dumps({"accepted": False, "reason": "the board moved", "offsets_dps": [1, 2, 3]})
    )
    window.open_paths([str(refused)])
    assert "Not imported" in window.banner.text() and len(asked) == 2  # nothing to ask about


def test_a_calibration_dropped_with_no_device_says_what_to_do(make_window, tmp_path):
    window = make_window(start_live=False)
    calibration = tmp_path / "gyro.json"
    calibration.write_text(json.dumps({"accepted": True, "offsets_dps": [0, 0, 0]}))
    window.open_paths([str(calibration)])
    assert "connect the device it is for" in window.banner.text()
