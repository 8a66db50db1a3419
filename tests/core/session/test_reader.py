"""The reader thread: fan-out to listeners, error reporting, clean shutdown; the ring buffer."""

import threading
import time

import numpy as np
import pytest

from imuscope.core.devices import open_device
from imuscope.core.devices.base import Device
from imuscope.core.session.reader import ReaderThread, run_for
from imuscope.core.session.ringbuffer import SampleRing
from imuscope.core.samples import SampleBlock


class Broken:
    def on_block(self, block):
        raise RuntimeError("listener bug")


class FailingDevice(Device):
    def _open(self):
        pass

    def _read(self, timeout_s):
        raise OSError(5, "Input/output error")

    def _close(self):
        self.closed = True


def test_every_listener_gets_every_sample_and_a_broken_one_is_detached(collector):
    good, other = collector(), collector()
    device = open_device("sim://?scenario=walk&duration_s=10")
    reader = run_for(device, 30.0, [good, Broken(), other])
    assert reader.error is None
    assert sum(len(b) for b in good.blocks) == 2500 == sum(len(b) for b in other.blocks)
    assert good.stopped and other.stopped
    assert "end" in good.events and "error" in good.events  # the broken listener was reported
    assert len(reader.listener_errors) == 1
    assert not reader.running and not device.is_open


def test_device_errors_are_stored_and_reported_not_swallowed(collector):
    listener = collector()
    device = FailingDevice("fake://")
    reader = run_for(device, 5.0, [listener])
    assert isinstance(reader.error, OSError)
    assert "error" in listener.events and listener.stopped
    assert getattr(device, "closed", False)


def test_stop_ends_a_realtime_device_promptly():
    reader = ReaderThread(open_device("sim://?scenario=mixed&realtime=1"))
    ring = SampleRing(1000)
    reader.add_listener(ring)
    reader.start()
    time.sleep(0.3)
    started = time.monotonic()
    reader.stop()
    assert time.monotonic() - started < 1.0
    assert not reader.running
    assert 25 <= ring.total_samples <= 150  # paced: ~250 samples/s, not as fast as possible
    assert not any(t.name == "imuscope-reader" for t in threading.enumerate())


def block_of(start, n):
    t = (np.arange(start, start + n) + 1) * 0.004
    return SampleBlock(
        time_s=t,
        acc_g=np.tile(t[:, None], (1, 3)),
        gyro_dps=np.zeros((n, 3)),
        mag_gauss=np.zeros((n, 3)),
    )


def test_ring_hands_out_only_new_samples_and_keeps_the_latest():
    ring = SampleRing(capacity_samples=100)
    ring.on_block(block_of(0, 30))
    new, cursor = ring.read_new(0)
    assert len(new) == 30 and cursor == 30
    ring.on_block(block_of(30, 90))  # overflows: the oldest 20 are overwritten
    new, cursor = ring.read_new(cursor)
    np.testing.assert_allclose(new.time_s, (np.arange(30, 120) + 1) * 0.004)
    held = ring.latest()
    assert len(held) == 100 and held.time_s[0] == pytest.approx(21 * 0.004)
    last_second = ring.latest(0.1)
    assert len(last_second) == 25
    np.testing.assert_allclose(last_second.acc_g[:, 0], last_second.time_s)


@pytest.mark.parametrize(
    "written", [50, 100, 137, 250]
)  # not yet full, full, wrapped, wrapped twice
def test_the_latest_seconds_are_the_same_across_the_rings_wrap(written):
    ring = SampleRing(capacity_samples=100)
    for start in range(0, written, 7):
        ring.on_block(block_of(start, min(7, written - start)))
    held = ring.latest()
    for seconds in (0.0, 0.004, 0.05, 0.2, 1.0):
        expected = held.slice_time(held.time_s[-1] - seconds + 1e-12, None)
        np.testing.assert_array_equal(ring.latest(seconds).time_s, expected.time_s)
