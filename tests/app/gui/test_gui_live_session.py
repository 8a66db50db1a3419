"""The window live: it draws the live session's results (the pipeline runs in the session's
worker thread, not the window's), and a log played as a live stream is the replay:// device."""

from __future__ import annotations

import threading

import numpy as np
import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")

from imuscope.core.devices.replay import replay_url_for  # noqa: E402
from imuscope.core.logs import write_log  # noqa: E402
from imuscope.core.simulator import simulate  # noqa: E402


def test_the_live_pipeline_runs_outside_the_gui_thread(make_window, qtbot):
    window = make_window(device_url="sim://?scenario=walk&realtime=1&seed=4")
    qtbot.waitUntil(lambda: window.plot_buffer.count > 100, timeout=20000)
    pipeline = window.live_view.pipeline
    threads = []
    original = pipeline.process

    def process(block):
        threads.append(threading.current_thread().name)
        return original(block)

    pipeline.process = process
    qtbot.waitUntil(lambda: len(threads) > 5, timeout=10000)
    assert set(threads) == {"imuscope-live-session"}
    assert threading.main_thread().name not in threads
    drawn = window.plot_buffer.count
    qtbot.waitUntil(
        lambda: window.plot_buffer.count > drawn + 50, timeout=10000
    )  # and the window draws on


def test_a_log_played_as_a_live_stream_goes_through_the_same_session(make_window, qtbot, tmp_path):
    block = simulate("walk", duration_s=3.0, seed=2)
    path = tmp_path / "walk.csv"
    write_log(path, block, {"source": "test"})
    window = make_window(start_live=False)
    assert window.connect_device(replay_url_for(path, speed=2))
    assert window.mode == "live" and window.live_session is not None
    qtbot.waitUntil(lambda: window.plot_buffer.count >= len(block), timeout=20000)
    time_s = window.plot_buffer.time()
    np.testing.assert_allclose(time_s[-len(block) :], block.time_s, atol=1e-6)
    np.testing.assert_allclose(
        window.plot_buffer.column("gyro_dps_x")[-len(block) :], block.gyro_dps[:, 0], atol=1e-3
    )
    qtbot.waitUntil(
        lambda: window.mode == "idle", timeout=10000
    )  # the log ended: the device is gone
    assert "stream ended" in window.statusBar().currentMessage()
    assert not [t for t in threading.enumerate() if t.name == "imuscope-live-session"]
