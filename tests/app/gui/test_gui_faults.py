"""The window through a yanked USB cable (fake 1056 behind the real driver) and an attach profile."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")

from imuscope.app.gui.main_window import MainWindow  # noqa: E402
from imuscope.app.settings import load_settings  # noqa: E402
from imuscope.core.logs import open_log  # noqa: E402


@pytest.fixture
def window(qtbot, qt_warnings):
    win = MainWindow(load_settings(), device_url="sim://?scenario=rest&usb=1&realtime=1&seed=5")
    qtbot.addWidget(win)
    win.resize(1200, 800)
    win.show()
    qtbot.waitExposed(win)
    qtbot.waitUntil(lambda: win.started_up, timeout=20000)
    qtbot.waitUntil(
        lambda: win.live is not None and win.live.ring.total_samples > 100, timeout=20000
    )
    yield win
    win.close()


@pytest.mark.parametrize("new_file", [False, True])
def test_unplug_mid_recording_shows_disconnected_keeps_running_and_resumes(
    window, qtbot, tmp_path, new_file
):
    if window.recording.split_on_replug_action.isChecked() != new_file:
        window.recording.split_on_replug_action.trigger()  # File → New file after a replug
    assert window.settings.new_file_after_replug == new_file
    fake = window.live.device.fake
    path = window.recording.record_to(tmp_path / "yanked.csv")
    qtbot.waitUntil(lambda: window.live.recorder.samples_written >= 250, timeout=20000)
    fake.unplug()
    qtbot.waitUntil(lambda: "disconnected" in window.banner_text(), timeout=10000)
    assert "disconnected" in window.device_label.text()
    assert (
        window.live is not None and window.recording.record_action.isChecked()
    )  # still connected, still recording
    before = window.live.ring.total_samples
    qtbot.wait(300)  # the window keeps drawing and answering while the cable is out
    assert window.isVisible()
    fake.replug(counter_start_ms=0)
    qtbot.waitUntil(lambda: "disconnected" not in window.banner_text(), timeout=10000)
    qtbot.waitUntil(lambda: window.live.ring.total_samples > before + 250, timeout=20000)
    recorder = window.recording.stop_recording()
    assert recorder.error is None
    assert recorder.paths == ([path, tmp_path / "yanked-2.csv"] if new_file else [path])
    times = np.concatenate([open_log(p).read_all().time_s for p in recorder.paths])
    assert np.all(np.diff(times) > 0), "the recording's timeline went backwards across the replug"
    assert len(times) == recorder.samples_written


def test_the_profile_is_applied_on_attach_and_reaches_the_recording(qtbot, qt_warnings, tmp_path):
    from imuscope.core.calibration.profiles import load_profile, save_profile

    profile = load_profile("SIM-1056")
    profile.set_gyro({"offsets_dps": [0.5, 0.0, 0.0]})
    save_profile(profile)
    win = MainWindow(load_settings(), device_url="sim://?scenario=rest&realtime=1&seed=5")
    qtbot.addWidget(win)
    win.show()
    qtbot.waitUntil(
        lambda: win.live is not None and win.live.attach.profile_header is not None, timeout=20000
    )
    header = win.live.attach.profile_header
    # the simulator takes offsets host-side like a 1056: applied on attach, not again by processing
    assert header["applied_on_device"] == ["gyro offsets"] and "gyro_offsets_dps" not in header
    qtbot.waitUntil(
        lambda: win.live_view._profile_generation == win.live.attach.generation, timeout=5000
    )
    path = win.recording.record_to(tmp_path / "profiled.csv")
    qtbot.waitUntil(lambda: win.live.recorder.samples_written >= 50, timeout=20000)
    win.recording.stop_recording()
    log = open_log(path)
    assert log.header["profile"]["applied_on_device"] == ["gyro offsets"]
    assert log.header["calibration"]["host"]["gyro_offsets_dps"] == [0.5, 0.0, 0.0]
    truth_bias_x = win.live.device.simulator.errors.gyro_bias_dps[0]
    assert np.mean(log.read_all().gyro_dps[:, 0]) == pytest.approx(truth_bias_x - 0.5, abs=0.05)
    win.close()
