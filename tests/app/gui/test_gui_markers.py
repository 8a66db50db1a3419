"""Markers from the window: M while recording, shown on replay, N / Shift+N jump between them."""

from __future__ import annotations

import time

import numpy as np
import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")


def test_markers_set_while_recording_show_on_replay_and_n_jumps_between_them(
    make_window, qtbot, tmp_path
):
    from imuscope.core.session.recorder import MARKER_COLUMN

    window = make_window(device_url="sim://?scenario=walk&realtime=1&seed=4")
    assert not window.markers.marker_action.isEnabled()
    assert (
        window.markers.add_marker() is None
        and "press Record first" in window.statusBar().currentMessage()
    )
    path = window.recording.record_to(tmp_path / "marked.csv")
    assert window.markers.marker_action.isEnabled()
    qtbot.waitUntil(lambda: window.live.recorder.samples_written > 100, timeout=20000)
    pressed = time.monotonic()
    window.markers.marker_action.trigger()  # M
    qtbot.wait(700)
    apart_s = time.monotonic() - pressed  # 0.7 s, or more on a busy machine
    window.markers.marker_action.trigger()
    assert "Marker 2 set" in window.statusBar().currentMessage()
    assert "2 markers" in window.recording.record_label.text()
    # live, each marker is a line in every plot that scrolls with the data
    live_lines = window.plots._marker_lines
    assert len(live_lines) == 2 * len(window.plots.plots)
    qtbot.wait(300)
    newest = float(window.plot_buffer.time()[-1])
    acc_lines = [(line, time_s) for key, line, time_s in live_lines if key == "acc"]
    # each at the newest sample on screen then (the real-time simulator's clock runs with the wall's)
    assert acc_lines[1][1] - acc_lines[0][1] == pytest.approx(apart_s, abs=0.3)
    # drawn at time − the newest sample of the plot's last redraw (which may trail the buffer by a
    # redraw or two on a busy machine): one offset for both lines, a recent sample's time
    offsets = [time_s - line.value() for line, time_s in acc_lines]
    assert offsets[0] == pytest.approx(offsets[1], abs=1e-9)
    assert newest - 1.0 <= offsets[0] <= newest + 1e-9
    for line, time_s in acc_lines:
        assert line.value() < 0.0
    window.recording.stop_recording()
    assert not window.markers.marker_action.isEnabled()

    with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
        window.replay.open_files([path])
    block = window.loaded.block
    marks = block.extra[MARKER_COLUMN]
    at = np.flatnonzero(np.isfinite(marks))
    np.testing.assert_array_equal(marks[at], [1, 2])
    times = block.time_s[at]
    assert times[1] - times[0] == pytest.approx(apart_s, abs=0.3)  # as far apart as the presses
    lines = [line for _, line, _ in window.plots._marker_lines]
    assert len(lines) == 2 * len(window.plots.plots)
    assert sorted({round(line.value(), 6) for line in lines}) == pytest.approx(times)

    window.replay.seek(window.clock.start_s)
    window.markers.next_marker_action.trigger()  # N
    assert window.clock.position_s == pytest.approx(times[0], abs=0.005)
    window.markers.next_marker_action.trigger()
    assert window.clock.position_s == pytest.approx(times[1], abs=0.005)
    window.markers.next_marker_action.trigger()
    assert window.clock.position_s == pytest.approx(times[1], abs=0.005)
    assert "No further marker" in window.statusBar().currentMessage()
    window.markers.previous_marker_action.trigger()  # Shift+N
    assert window.clock.position_s == pytest.approx(times[0], abs=0.005)
    assert window.plots.cursor_time_s == pytest.approx(times[0], abs=0.005)
