"""replay:// — a log served as a device: every sample once, paced by its timestamps × speed."""

from __future__ import annotations

import time

import numpy as np
import pytest

from imuscope.core.devices.registry import open_device
from imuscope.core.devices.replay import ReplayDevice, replay_url_for
from imuscope.core.errors import LogFormatError
from imuscope.core.logs import CsvV1Writer, read_log
from imuscope.core.session.reader import ReaderThread
from imuscope.core.samples import SampleBlock
from imuscope.core.simulator import simulate

HEADER = {
    "device": "PhidgetSpatial 3/3/3 1056",
    "serial": "301234",
    "firmware": 402,
    "data_interval_ms": 8,
    "sample_interval_ms": 4,
    "calibration": {"gyro_offsets_dps": [0.1, 0, 0]},
}


@pytest.fixture(scope="module")
def log_path(tmp_path_factory):
    """A 2 s simulated recording (500 samples at 4 ms) in a folder whose name needs quoting."""
    path = tmp_path_factory.mktemp("replay") / "my log?.csv"
    with CsvV1Writer(path, HEADER) as writer:
        writer.write(simulate("walk", duration_s=2.0, seed=2))
    return path


def drain(device, limit_s=30.0):
    blocks = []
    deadline = time.monotonic() + limit_s
    while not device.exhausted and time.monotonic() < deadline:
        block = device.read(0.05)
        if block is not None:
            blocks.append(block)
    return blocks


def test_url_round_trip_and_info(log_path):
    url = replay_url_for(log_path, speed=2)
    assert url.startswith("replay:///") and "%3F" in url and url.endswith("?speed=2")
    device = open_device(url)
    assert isinstance(device, ReplayDevice) and device.speed == 2.0
    info = device.info
    assert (info.kind, info.name, info.serial, info.firmware) == (
        "replay",
        "PhidgetSpatial 3/3/3 1056",
        "301234",
        "402",
    )
    assert info.is_live is False
    assert info.data_interval_ms == 8 and info.sample_interval_ms == 4
    assert info.calibration == {"gyro_offsets_dps": [0.1, 0, 0]}


def test_fast_replay_delivers_every_sample_once_then_ends(log_path):
    expected = read_log(log_path)
    with open_device(replay_url_for(log_path) + "?fast=1") as device:
        start = time.monotonic()
        blocks = drain(device)
        elapsed = time.monotonic() - start
        events = [e.kind for e in device.poll_events()]
    got = SampleBlock.concat(blocks)
    np.testing.assert_array_equal(got.time_s, expected.time_s)
    np.testing.assert_array_equal(got.acc_g, expected.acc_g)
    np.testing.assert_array_equal(got.mag_valid, expected.mag_valid)
    assert elapsed < 1.0  # a 2 s log, as fast as possible
    assert events == ["connected", "end"]
    assert device.exhausted


@pytest.mark.parametrize("speed", [1.0, 4.0])
def test_paced_replay_honours_speed(log_path, speed):
    with open_device(replay_url_for(log_path, speed=speed)) as device:
        start = time.monotonic()
        blocks = drain(device)
        elapsed = time.monotonic() - start
    log_span = blocks[-1].time_s[-1] - blocks[0].time_s[0]
    assert log_span / speed * 0.9 < elapsed < log_span / speed * 1.6 + 0.2
    wall_block_s = np.median([b.duration_s for b in blocks]) / speed
    assert 0.010 < wall_block_s <= 0.021  # ~20 ms of wall time per block at any speed


def test_loop_keeps_time_monotonic(log_path):
    once = read_log(log_path)
    with open_device(replay_url_for(log_path, loop=True) + "&speed=0") as device:
        got = []
        while sum(map(len, got)) < 2 * len(once) + 10:
            got.append(device.read(0.1))
        assert not device.exhausted
    times = SampleBlock.concat(got).time_s
    assert np.all(np.diff(times) > 0)
    period = once.time_s[-1] - once.time_s[0] + 0.004
    np.testing.assert_allclose(times[len(once) : 2 * len(once)], once.time_s + period, atol=1e-9)


def test_seek_pause_resume_and_speed(log_path):
    device = ReplayDevice("replay://test", log_path, speed=1.0)
    with device:
        first = device.read(1.0)
        assert first.time_s[0] == pytest.approx(0.004)
        device.seek(1.5)
        after_seek = device.read(1.0)
        assert 1.5 <= after_seek.time_s[0] < 1.505
        assert any(e.kind == "seek" for e in device.poll_events())
        device.pause()
        assert device.read(0.1) is None and device.paused
        device.resume()
        assert device.read(1.0).time_s[0] > after_seek.time_s[-1]
        device.set_speed(0)
        rest = drain(device, limit_s=5)
        assert rest[-1].time_s[-1] == pytest.approx(2.0)
        assert device.position_s == pytest.approx(2.0) == device.end_time_s
        device.seek(0.0)  # after the end: a seek starts again
        assert not device.exhausted and device.read(0.1).time_s[0] == pytest.approx(0.004)


def test_through_the_reader_thread(log_path, collector):
    listener = collector()
    reader = ReaderThread(open_device(replay_url_for(log_path, speed=0)))
    reader.add_listener(listener)
    with reader:
        assert reader.wait_finished(10)
    assert reader.error is None and listener.stopped and "end" in listener.events
    assert sum(map(len, listener.blocks)) == len(read_log(log_path))


def test_bad_row_midway_is_an_error_event_after_the_good_rows(tmp_path):
    path = tmp_path / "bad.csv"
    rows = "".join(f"{i * 0.004:.3f},0,0,1\n" for i in range(100))
    path.write_text("# imuscope log v1\ntime_s,acc_x_g,acc_y_g,acc_z_g\n" + rows + "0.5,0,zz,1\n")
    with ReplayDevice("replay://bad", path, speed=0, chunk_samples=64) as device:
        blocks = drain(device)
        events = device.poll_events()
    assert sum(map(len, blocks)) == 100  # every row before the bad line, even from its chunk
    error = [e for e in events if e.kind == "error"]
    assert error and "bad.csv:103" in error[0].message and "zz" in error[0].message
    assert isinstance(device.error, LogFormatError)


def test_bad_header_fails_at_open(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("not a log\n")
    with pytest.raises(LogFormatError, match="unknown log format"):
        open_device(replay_url_for(path))


def test_imported_formats_replay_too(tmp_path):
    path = tmp_path / "imu.npz"
    n = 100
    np.savez(
        path,
        gyr=np.zeros((n, 3)),
        acc=np.tile([0, 0, 9.80665], (n, 1)),
        sampling_rate=np.float64(100.0),
    )
    with open_device(replay_url_for(path, speed=0)) as device:
        block = SampleBlock.concat(drain(device))
        assert device.info.sample_interval_ms == pytest.approx(10.0)
    assert len(block) == n and np.allclose(block.acc_g[:, 2], 1.0)


def test_interval_estimated_when_the_header_has_none(tmp_path):
    path = tmp_path / "xio.csv"
    rows = "".join(f"{i * 0.01:.2f},0,0,0\n" for i in range(50))
    path.write_text("Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s)\n" + rows)
    device = open_device(replay_url_for(path))
    assert device.info.sample_interval_ms == pytest.approx(10.0)
    assert device.info.name == "replay of xio-csv log"
