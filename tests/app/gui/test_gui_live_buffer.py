"""File → Save the last 10 minutes: what the live buffer holds becomes the log a recording started
then would have made, while the device stays live."""

from __future__ import annotations

from datetime import datetime, timezone

import numpy as np
import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")

from imuscope.core.logs import open_log  # noqa: E402

REST_URL = "sim://?scenario=rest&realtime=1&seed=4"
WALK_URL = "sim://?scenario=walk&realtime=1&seed=4"


def _save(window, qtbot, path):
    with qtbot.waitSignal(window.recording.buffer_saved, timeout=20000) as saved:
        assert window.recording.save_live_buffer(path) == path
    return saved.args[0]


def test_the_last_minutes_become_a_log_with_the_truth_and_the_device_stays_live(
    make_window, qtbot, tmp_path
):
    window = make_window(device_url=WALK_URL)
    qtbot.waitUntil(lambda: window.live.ring.total_samples > 750, timeout=20000)  # 3 s
    path = _save(window, qtbot, tmp_path / "forgot.csv")
    log = open_log(path)
    block = log.read_all()
    assert len(block) >= 750 and np.diff(block.time_s) == pytest.approx(
        0.004, abs=1e-6
    )  # every raw sample
    assert log.header["serial"] == "SIM-1056" and "host" in log.header["calibration"]
    assert log.header["profile"] is not None and log.header["app_engine"] == window.settings.engine
    # the simulator's ground truth rides along, as in a recording: the replay can be scored
    quat, pos = window.live.truth_at(block.time_s)
    np.testing.assert_allclose(block.true_quat, quat, atol=1e-6)
    np.testing.assert_allclose(block.true_pos_m, pos, atol=1e-6)
    started = datetime.fromisoformat(log.header["recorded_at"])
    assert (datetime.now(timezone.utc) - started).total_seconds() == pytest.approx(
        block.duration_s, abs=3.0
    )
    assert str(path) in window.settings.recent_files and "Saved the last" in window.banner.text()
    assert window.mode == "live" and window.live is not None  # nothing interrupted
    count = window.live.ring.total_samples
    qtbot.waitUntil(lambda: window.live.ring.total_samples > count + 50, timeout=10000)
    # the banner's button replays the clip
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.banner.action_button.click()
    assert (
        window.mode == "replay"
        and window.loaded.path == path
        and len(window.loaded.block) == len(block)
    )


def test_a_saved_buffer_starts_where_the_corrections_last_changed(make_window, qtbot, tmp_path):
    window = make_window(device_url=REST_URL)
    qtbot.waitUntil(lambda: window.live.ring.total_samples > 500, timeout=20000)
    window.live.device.set_gyro_offsets([0.5, 0.0, 0.0])
    changed_at = window.live.ring.total_samples
    qtbot.waitUntil(lambda: window.live.ring.total_samples > changed_at + 300, timeout=20000)
    log = open_log(_save(window, qtbot, tmp_path / "after-offsets.csv"))
    assert log.header["calibration"]["host"]["gyro_offsets_dps"] == [0.5, 0.0, 0.0]
    gyro_x = log.read_all().gyro_dps[:, 0]
    bias_x = window.live.device.simulator.errors.gyro_bias_dps[0]
    # no sample from before the change (bias, not bias − 0.5), down to the first 25
    assert np.mean(gyro_x[:25]) == pytest.approx(bias_x - 0.5, abs=0.1)
    assert len(gyro_x) < window.live.ring.total_samples - 400


def test_with_no_device_it_says_so(make_window, tmp_path):
    window = make_window(start_live=False)
    assert window.recording.save_live_buffer(tmp_path / "nothing.csv") is None
    assert window.banner.isVisible() and "Connect a device" in window.banner.text()
    assert not (tmp_path / "nothing.csv").exists()


def test_from_the_menu_it_goes_into_the_recording_folder_named_by_its_start(
    make_window, qtbot, tmp_path
):
    window = make_window(device_url=REST_URL)
    window.settings.record_dir = str(tmp_path / "logs")
    qtbot.waitUntil(lambda: window.live.ring.total_samples > 500, timeout=20000)
    with qtbot.waitSignal(window.recording.buffer_saved, timeout=20000) as saved:
        window.recording.save_buffer_action.trigger()
    path = saved.args[0]
    assert path.parent == tmp_path / "logs" and path.name.endswith("-buffer.csv")
    started = datetime.fromisoformat(open_log(path).header["recorded_at"]).astimezone()
    assert path.name.startswith(
        f"imuscope-{started:%Y%m%d-%H%M%S}"
    )  # named by when its first sample came
