"""File → Record for a set time…: exactly so many minutes of samples, then the recording stops by
itself and offers to replay the log."""

from __future__ import annotations

import numpy as np
import pytest
from pyqtgraph.Qt import QtWidgets

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")

from imuscope.core.logs import open_log  # noqa: E402

REST_URL = "sim://?scenario=rest&realtime=1&seed=6"


def _answers(monkeypatch, minutes, path, accepted=True):
    asked = []
    monkeypatch.setattr(
        QtWidgets.QInputDialog,
        "getDouble",
        staticmethod(
            lambda parent, title, label, value, *rest: (asked.append(value), (minutes, accepted))[1]
        ),
    )
    monkeypatch.setattr(
        QtWidgets.QFileDialog,
        "getSaveFileName",
        staticmethod(
            lambda parent, title, suggestion, filters: (str(path), filters.split(";;")[0])
        ),
    )
    return asked


def test_a_recording_of_a_set_time_holds_exactly_that_and_stops_by_itself(
    make_window, qtbot, monkeypatch, tmp_path
):
    window = make_window(device_url=REST_URL)
    qtbot.waitUntil(lambda: window.live.ring.total_samples > 50, timeout=20000)
    path = tmp_path / "still-3s.csv"
    asked = _answers(monkeypatch, 0.05, path)  # 3 s
    window.recording.timed_record_action.trigger()
    assert asked == [10.0]  # the dialog offers 10 minutes the first time
    assert window.recording.record_action.isChecked() and window.settings.timed_record_min == 0.05
    window.recording.update_label()
    assert " / 00:03" in window.recording.record_label.text()
    with qtbot.waitSignal(window.recording.recording_finished, timeout=20000) as finished:
        pass
    assert (
        finished.args[0] == path
        and not window.recording.record_action.isChecked()
        and window.live.recorder is None
    )
    block = open_log(path).read_all()
    assert len(block) == 750 and np.allclose(
        np.diff(block.time_s), 0.004
    )  # 3 s of 4 ms samples, not one more
    assert open_log(path).header["planned_duration_s"] == 3.0
    assert "Recorded 00:03 (750 samples)" in window.banner.text()
    assert window.mode == "live"  # the device stays live
    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.banner.action_button.click()  # Replay it
    assert window.mode == "replay" and window.loaded.path == path


def test_cancelled_it_records_nothing_and_record_stops_it_early(
    make_window, qtbot, monkeypatch, tmp_path
):
    window = make_window(device_url=REST_URL)
    qtbot.waitUntil(lambda: window.live.ring.total_samples > 50, timeout=20000)
    _answers(monkeypatch, 5.0, tmp_path / "x.csv", accepted=False)
    window.recording.timed_record_action.trigger()
    assert window.live.recorder is None and not window.recording.record_action.isChecked()
    path = tmp_path / "early.csv"
    _answers(monkeypatch, 5.0, path)
    window.recording.timed_record_action.trigger()
    qtbot.waitUntil(
        lambda: window.live.recorder is not None and window.live.recorder.samples_written > 100,
        timeout=20000,
    )
    window.recording.record_action.trigger()  # Stop recording, before the 5 minutes
    assert window.live.recorder is None and not window.live.recording_complete
    assert 100 <= len(open_log(path).read_all()) < 5 * 60 * 250
