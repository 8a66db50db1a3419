"""Device → Stream over UDP: what the window shows goes out as one JSON datagram per sample,
live and on a replay as it plays."""

from __future__ import annotations

import time

import numpy as np
import pytest
from pyqtgraph.Qt import QtWidgets

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")

WALK_URL = "sim://?scenario=walk&realtime=1&seed=2"


def _answer_the_dialog(monkeypatch, text: str, accepted: bool = True):
    asked = []

    def get_text(parent, title, label, text=""):
        asked.append(text)
        return answer, accepted

    answer = text
    monkeypatch.setattr(QtWidgets.QInputDialog, "getText", staticmethod(get_text))
    return asked


def _column(messages, key, names="xyz"):
    return np.array([[m[key][name] for name in names] for m in messages])


def test_live_samples_go_out_with_the_attitude_and_position_on_screen(
    make_window, qtbot, monkeypatch, udp_listener
):
    window = make_window(device_url=WALK_URL)
    asked = _answer_the_dialog(monkeypatch, udp_listener.address)
    window.udp_output.action.trigger()  # Device → Stream over UDP…
    assert asked == ["127.0.0.1:9870"]  # the dialog offers the default (then the last address used)
    assert (
        window.udp_output.streamer is not None
        and window.settings.udp_target == udp_listener.address
    )
    qtbot.waitUntil(lambda: udp_listener.poll() >= 500, timeout=20000)  # 2 s of samples
    messages = udp_listener.messages
    assert [m["seq"] for m in messages] == list(range(len(messages)))
    times = np.array([m["timestamp"] for m in messages])
    assert np.allclose(np.diff(times), 0.004)  # every sample of the 4 ms data interval, in order
    # the values are those the plots show for the same samples
    shown_t = window.plot_buffer.time()
    rows = np.searchsorted(shown_t, times)
    inside = rows < len(shown_t)
    rows = rows[inside]
    assert inside.sum() > 400 and np.array_equal(shown_t[rows], times[inside])
    for key, names, columns in (
        ("quat", "wxyz", ("qw", "qx", "qy", "qz")),
        ("pos_m", "xyz", ("pos_m_x", "pos_m_y", "pos_m_z")),
        ("gyro_dps", "xyz", ("gyro_dps_x", "gyro_dps_y", "gyro_dps_z")),
    ):
        shown = np.column_stack([window.plot_buffer.column(c)[rows] for c in columns])
        np.testing.assert_allclose(
            _column(messages, key, names)[inside], shown, rtol=1e-6, atol=1e-9, err_msg=key
        )
    window._update_status()
    assert (
        window.udp_output.label.isVisible()
        and f"UDP → {udp_listener.address} · " in window.udp_output.label.text()
    )

    # Reset position resets it for the listener too
    window.reset_position()
    count = udp_listener.poll()
    qtbot.waitUntil(lambda: udp_listener.poll() > count + 25, timeout=10000)
    after = udp_listener.messages[count + 1 : count + 25]
    assert np.abs(_column(after, "pos_m")).max() < 0.05

    # unchecked: nothing more goes out
    window.udp_output.action.trigger()
    assert (
        window.udp_output.streamer is None
        and not window.udp_output.action.isChecked()
        and not window.udp_output.label.isVisible()
    )
    qtbot.wait(100)
    count = udp_listener.poll()
    qtbot.wait(400)
    assert udp_listener.poll() == count


def test_a_wrong_address_is_refused_in_the_banner_and_nothing_is_streamed(make_window, monkeypatch):
    window = make_window(device_url=WALK_URL)
    _answer_the_dialog(monkeypatch, "localhost:70000")
    window.udp_output.action.trigger()
    assert window.udp_output.streamer is None and not window.udp_output.action.isChecked()
    assert "Cannot stream over UDP" in window.banner.text() and "65535" in window.banner.text()
    _answer_the_dialog(monkeypatch, "127.0.0.1:9999", accepted=False)  # Cancel
    window.udp_output.action.trigger()
    assert window.udp_output.streamer is None and not window.udp_output.action.isChecked()
    assert window.settings.udp_target == "127.0.0.1:9870"


def test_a_replay_streams_the_rows_the_cursor_passes_while_it_plays(
    replay, sim_log, qtbot, udp_listener
):
    window = replay(sim_log)
    assert window.udp_output.stream_to(udp_listener.address)
    qtbot.wait(300)
    assert udp_listener.poll() == 0  # a paused replay sends nothing
    window.toggle_play()
    qtbot.waitUntil(lambda: udp_listener.poll() >= 250, timeout=20000)  # 1 s of the log
    window.toggle_play()
    qtbot.wait(100)
    messages = list(udp_listener.messages[: udp_listener.poll()])
    block, results = window.loaded.block, window.loaded.results
    first = int(np.searchsorted(block.time_s, messages[0]["timestamp"]))
    rows = slice(first, first + len(messages))
    # consecutive rows of the log, none skipped or repeated, with the log's own times
    assert [m["timestamp"] for m in messages] == block.time_s[rows].tolist()
    np.testing.assert_allclose(
        _column(messages, "quat", "wxyz"), results.quat[rows], rtol=1e-6, atol=1e-9
    )
    np.testing.assert_allclose(
        _column(messages, "pos_m"), window.session.replay_pos[rows], rtol=1e-6, atol=1e-9
    )
    count = len(udp_listener.messages)
    qtbot.wait(300)
    assert udp_listener.poll() == count  # paused again: nothing more

    # a seek while playing sends the sample it lands on, not everything skipped over
    window.toggle_play()
    window.replay.seek(9.0)
    deadline = time.monotonic() + 10
    while udp_listener.poll() < count + 10 and time.monotonic() < deadline:
        qtbot.wait(20)
    window.toggle_play()
    after_seek = [m["timestamp"] for m in udp_listener.messages[count:]]
    jump = int(np.argmax(np.array(after_seek) >= 9.0 - 1e-9))
    assert after_seek[jump] == pytest.approx(9.0, abs=0.1)
    assert len(after_seek) - jump < 250  # not the ~1500 samples between the old cursor and 9 s
    assert np.all(np.diff(after_seek[jump:]) > 0)

    # a frame too short to reach the next sample sends nothing more (no sample twice)
    count = udp_listener.poll()
    window.clock.playing = True  # no event is processed in between: the frame timer cannot move it
    index = window.clock.index()
    window.udp_output.send_replay(index, jumped=True)
    window.udp_output.send_replay(index)
    window.clock.playing = False
    qtbot.wait(100)
    assert udp_listener.poll() == count + 1


def test_the_window_shows_a_stream_received_from_another_machine(make_window, qtbot, tmp_path):
    """Device picker → UDP stream: what another imuscope sends is plotted, fused and recorded here."""
    import socket

    from imuscope.core.logs import open_log
    from imuscope.core.motion.pipeline import process_block
    from imuscope.core.simulator import simulate
    from imuscope.core.udp.stream import UdpStreamer

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    window = make_window(device_url=f"udp://127.0.0.1:{port}")
    assert (
        window.mode == "live" and not window.zero_gyro_action.isEnabled()
    )  # the remote 1056 is not ours to zero
    block = simulate("rotate", duration_s=6.0, seed=2)
    results = process_block(block)
    path = window.recording.record_to(tmp_path / "remote.csv")
    with UdpStreamer(("127.0.0.1", port)) as streamer:
        for start in range(0, len(block), 25):  # 0.1 s of samples at a time, in about real time
            streamer.send(
                block.take(slice(start, start + 25)), results.take(slice(start, start + 25))
            )
            qtbot.wait(20)
    qtbot.waitUntil(lambda: window.plot_buffer.count >= 1000, timeout=20000)
    window._update_status()
    assert (
        f"UDP stream on 127.0.0.1:{port} (from this machine only, unsigned)"
        in window.device_label.text()
    )
    shown = window.plot_buffer.time()
    rows = np.searchsorted(block.time_s, shown)
    np.testing.assert_allclose(
        window.plot_buffer.column("gyro_dps_z"), block.gyro_dps[rows, 2], rtol=1e-6, atol=1e-9
    )
    assert np.isfinite(window.plot_buffer.column("qw")).all()  # fused here
    window.recording.stop_recording()
    log = open_log(path).read_all()
    assert len(log) >= 1000 and np.allclose(
        log.time_s, block.time_s[np.searchsorted(block.time_s, log.time_s)]
    )


def test_the_window_takes_a_signed_stream_and_warns_of_a_key_others_can_read(
    make_window, qtbot, tmp_path
):
    import socket

    from imuscope.core.motion.pipeline import process_block
    from imuscope.core.simulator import simulate
    from imuscope.core.udp.stream import UdpStreamer

    key = b"0123456789abcdef0123456789abcdef"
    key_file = tmp_path / "stream.key"
    key_file.write_bytes(key)
    key_file.chmod(0o644)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    window = make_window(device_url=f"udp://127.0.0.1:{port}?key_file={key_file}")
    block = simulate("rotate", duration_s=1.0, seed=2)
    results = process_block(block)
    with (
        UdpStreamer(("127.0.0.1", port)) as unsigned,
        UdpStreamer(("127.0.0.1", port), key=key) as signed,
    ):
        unsigned.send(block.take(slice(0, 50)), results.take(slice(0, 50)))
        signed.send(block.take(slice(50, 250)), results.take(slice(50, 250)))
    qtbot.waitUntil(lambda: window.plot_buffer.count >= 200, timeout=20000)
    window._update_status()
    assert (
        f"UDP stream on 127.0.0.1:{port} (from this machine only, signed)"
        in window.device_label.text()
    )
    assert (
        window.live.device.counters.unauthenticated == 50
        and "bad 50" in window.counters_label.text()
    )
    qtbot.waitUntil(
        lambda: "other users of this machine can read or change the key" in window.banner_text(),
        timeout=5000,
    )
    np.testing.assert_allclose(window.plot_buffer.time(), block.time_s[50:250])
