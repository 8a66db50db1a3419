"""The window opens a multi-file export (dropped folder or zip) as one recording, through imuscope.core.logs."""

from __future__ import annotations

import numpy as np
import pytest

from tests.support.formats import Motion, sensor_logger_files, write_files, ximu3_files

pytestmark = pytest.mark.gui


def test_a_dropped_export_folder_and_zip_replay_as_one_recording(make_window, qtbot, tmp_path):
    motion = Motion()
    phone = write_files(tmp_path / "phone", sensor_logger_files(motion))
    zipped = write_files(tmp_path / "ximu3.zip", ximu3_files(motion), as_zip=True)
    window = make_window(start_live=False)
    window.open_paths([phone])
    qtbot.waitUntil(lambda: window.loaded is not None, timeout=60000)
    assert window.loaded.path == phone and window.mode == "replay"
    assert window.replay.log_choice.count() == 1
    assert window.banner.kind != "error" or not window.banner.isVisible()
    block = window.loaded.block
    assert block.has_sensor("gyro") and block.has_sensor("acc") and block.has_sensor("mag")
    assert np.median(np.linalg.norm(block.acc_g[block.acc_valid], axis=1)) == pytest.approx(
        1.0, abs=0.01
    )
    window.open_paths([zipped])
    qtbot.waitUntil(
        lambda: window.loaded is not None and window.loaded.path == zipped, timeout=60000
    )
    assert window.banner.kind != "error" or not window.banner.isVisible()


def test_a_gravity_removed_recording_is_refused_by_name(make_window, qtbot, tmp_path):
    """As `imuscope process` refuses it: no trajectory from an accelerometer without gravity."""
    files = sensor_logger_files(Motion(), total=False)
    del files["Gravity.csv"]  # the phone's "user" acceleration alone
    folder = write_files(tmp_path / "no_gravity", files)
    window = make_window(start_live=False)
    with qtbot.waitSignal(window.replay.load_failed, timeout=60000) as failed:
        window.open_paths([folder])
    message = failed.args[0]
    assert "no_gravity" in message and "gravity removed" in message
    assert window.loaded is None
