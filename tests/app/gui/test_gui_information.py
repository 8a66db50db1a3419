"""Device → Information…: the live device's facts, refreshed, or a loaded log's header."""

from __future__ import annotations

import json

import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")


def test_the_live_device_describes_itself_and_its_counters_move(make_window, qtbot, tmp_path):
    window = make_window(device_url="sim://?scenario=rest&realtime=1&seed=4&usb=1")
    qtbot.waitUntil(lambda: window.live.device.counters.samples > 100, timeout=20000)
    dialog = window.device_tools.show_information()
    assert dialog.isVisible() and dialog.windowTitle() == "Device SIM-1056"
    assert dialog.value("device", "serial") == "SIM-1056"
    assert dialog.value("state") == "connected"
    # through the USB driver: the factory calibration read from the device, and the host's corrections
    assert dialog.value("corrections in force", "host", "gyro_offsets_dps") == "[0, 0, 0]"
    assert dialog.value("corrections in force", "factory", "accel_gain_pos").startswith("[1.02")
    assert dialog.value("profile", "file").endswith("SIM-1056.json")
    # how the samples are processed: the engine with every parameter in force, the detector
    assert (
        dialog.value("processing", "engine") == "tuned"
        and dialog.value("processing", "engine_parameters", "tauMag") == "20"
    )
    assert dialog.value("processing", "zupt_thresholds", "window_s") == "0.1"
    samples = int(dialog.value("counters", "samples"))
    qtbot.waitUntil(
        lambda: int(dialog.value("counters", "samples")) > samples + 100, timeout=5000
    )  # refreshed
    copied = json.loads(dialog.copy())
    assert copied["device"]["serial"] == "SIM-1056" and copied["counters"]["samples"] > samples
    assert dialog.value("recording") == "not recording"
    window.recording.record_to(tmp_path / "described.csv")
    qtbot.waitUntil(
        lambda: (
            str(dialog.value("recording", "file")).endswith("described.csv")
            and int(dialog.value("recording", "samples_written")) > 0
        ),
        timeout=5000,
    )
    window.recording.stop_recording()
    dialog.close()


def test_a_loaded_log_shows_its_header_as_written(replay, write_sim_log, tmp_path):
    path = write_sim_log(
        tmp_path / "described.csv", "rest", 3.0, seed=2, serial="301234", site="bench 4"
    )
    window = replay(path)
    dialog = window.device_tools.show_information()
    assert dialog.windowTitle() == "Log described.csv"
    assert (
        dialog.value("header", "serial") == "301234" and dialog.value("header", "site") == "bench 4"
    )
    assert (
        dialog.value("samples") == "750"
        and dialog.value("processed with", "engine") == window.loaded.engine
    )
    # a still log: the automatic detector runs the INS, and the dialog says why
    assert (
        dialog.value("processed with", "engine in use") == "ins"
        and window.loaded.mounting["mounting"]["kind"] == "still"
    )
    assert "still (at rest in" in dialog.value("processed with", "automatic detector")
    assert dialog.value("processed with", "engine_parameters", "smoother") == "true"
    assert dialog.value("processed with", "zupt_thresholds", "gyro_threshold_dps") == "8"
    assert dialog.value("sample interval_ms", "median") == "4"
    mag_valid = window.loaded.block.mag_valid  # the simulator drops compass readings now and then
    assert (
        dialog.value("valid readings", "compass")
        == f"{mag_valid.sum():,} ({100 * mag_valid.mean():.1f} %)"
    )
    assert dialog.value("valid readings", "gyroscope") == "750 (100.0 %)"
    assert json.loads(dialog.copy())["file"] == str(path)
    dialog.close()


def test_with_nothing_to_describe_it_says_so(make_window):
    window = make_window(start_live=False)
    assert window.device_tools.show_information() is None
    assert "nothing to describe" in window.banner.text()
