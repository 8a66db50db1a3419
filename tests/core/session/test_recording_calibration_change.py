"""A log's header is true of every sample in it, also when the corrections change around it.

The device applies a new setting (gyro offsets, compass correction) at the start of a read; a
recording started just then must wait for it, and one in progress goes on in its next file
under a header that describes the new corrections, from exactly the first sample they apply to.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from imuscope.core.session.live_source import LiveSource
from imuscope.core.devices import open_device
from imuscope.core.logs import open_log
from imuscope.core.session.reader import ReaderThread
from imuscope.core.session.recorder import Recorder
from imuscope.core.simulator import simulate

HEADER = {
    "device": "PhidgetSpatial 3/3/3 1056",
    "data_interval_ms": 4,
    "calibration": {"host": "old"},
}
URL = "sim://?scenario=rest&realtime=1&seed=5&block_ms=200&usb={usb}"
BOTH_BACKENDS = pytest.mark.parametrize("usb", [0, 1], ids=["simulator", "usb-driver"])


def _wait(condition, timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


def _blocks(seconds: float = 2.0, per_block: int = 25):
    whole = simulate("rest", duration_s=seconds, seed=3)
    return [whole.take(slice(i, i + per_block)) for i in range(0, len(whole), per_block)], whole


# --- the recorder ----------------------------------------------------------------------------
@pytest.mark.parametrize("suffix", [".csv", ".csv.gz"])
def test_the_recorder_goes_on_in_the_next_file_under_the_new_header(tmp_path, suffix):
    blocks, whole = _blocks()
    recorder = Recorder(tmp_path / f"walk{suffix}", HEADER)  # fsync on, as in the app
    for block in blocks[:12]:
        recorder.on_block(block)
    recorder.continue_in_new_file(
        {**HEADER, "calibration": {"host": "new"}}, "the device's corrections changed"
    )
    for block in blocks[12:]:
        recorder.on_block(block)
    recorder.close()
    assert (
        recorder.paths == [tmp_path / f"walk{suffix}", tmp_path / f"walk-2{suffix}"]
        and recorder.error is None
    )
    first, second = (open_log(p) for p in recorder.paths)
    assert first.header["calibration"] == {"host": "old"} and "continues_from" not in first.header
    assert second.header["calibration"] == {"host": "new"}
    assert second.header["continues_from"] == f"walk{suffix}"
    assert second.header["continued_because"] == "the device's corrections changed"
    times = np.concatenate([first.read_all().time_s, second.read_all().time_s])
    np.testing.assert_allclose(
        times, whole.time_s, atol=1e-6
    )  # cut exactly there: nothing lost or doubled
    assert len(first.read_all()) == 12 * 25
    on_disk = sum(p.stat().st_size for p in recorder.paths)
    assert recorder.size_on_disk == on_disk  # what the status bar shows
    if suffix == ".csv":
        assert recorder.bytes_written == on_disk
    else:  # the text written, against what it takes compressed
        assert recorder.bytes_written > 3 * on_disk


def test_a_file_with_no_samples_yet_is_started_again_under_the_new_header(tmp_path):
    blocks, whole = _blocks(0.5)
    recorder = Recorder(tmp_path / "early.csv", HEADER, fsync=False)
    recorder.continue_in_new_file(
        {**HEADER, "calibration": {"host": "new"}}, "the device's corrections changed"
    )
    for block in blocks:
        recorder.on_block(block)
    recorder.close()
    assert recorder.paths == [tmp_path / "early.csv"]
    log = open_log(recorder.path)
    assert log.header["calibration"] == {"host": "new"} and "continues_from" not in log.header
    assert len(log.read_all()) == len(whole)


# --- the device ------------------------------------------------------------------------------
class _Order:
    """Listener noting the stream as it arrives: ('event', kind) and ('block', gyro x offset)."""

    def __init__(self, bias_x: float):
        self.bias_x = bias_x
        self.seen: list = []

    def on_block(self, block):
        # at rest the reading is bias − offset + noise (σ 0.095 °/s): even a 4-sample block's mean
        # tells an offset of 0.5 from none by 5 σ
        offset = self.bias_x - float(np.mean(block.gyro_dps[:, 0]))
        self.seen.append(("block", 0.5 if offset > 0.25 else 0.0))

    def on_event(self, event):
        self.seen.append(("event", event.kind))


@BOTH_BACKENDS
def test_the_device_announces_new_corrections_before_the_first_block_that_carries_them(usb):
    device = open_device(URL.format(usb=usb))
    order = _Order(device.simulator.errors.gyro_bias_dps[0])
    with ReaderThread(device) as reader:
        reader.add_listener(order)
        _wait(lambda: order.seen.count(("block", 0.0)) >= 2)
        device.set_gyro_offsets([0.5, 0.0, 0.0])
        _wait(lambda: order.seen.count(("block", 0.5)) >= 2)
        device.set_gyro_offsets([0.5, 0.0, 0.0])  # the same again: nothing changes, nothing to say
        count = len(order.seen)
        _wait(lambda: len(order.seen) >= count + 3)
    blocks_and_calibration = [
        item for item in order.seen if item[0] == "block" or item[1] == "calibration"
    ]
    change = blocks_and_calibration.index(("event", "calibration"))
    assert blocks_and_calibration.count(("event", "calibration")) == 1
    assert {offset for _, offset in blocks_and_calibration[:change]} == {0.0}
    assert {offset for _, offset in blocks_and_calibration[change + 1 :]} == {0.5}


# --- a live source, as the window uses it ----------------------------------------------------
@BOTH_BACKENDS
def test_a_recording_started_right_after_a_setting_describes_it_in_its_header(tmp_path, usb):
    """Without waiting for the device's next read, the header would carry the old offsets
    while the samples have the new ones."""
    source = LiveSource(URL.format(usb=usb)).start()
    try:
        _wait(lambda: source.pull().time_s.size)
        source.device.set_gyro_offsets([0.5, 0.0, 0.0])
        path = source.record_to(tmp_path / "right-after.csv")
        _wait(lambda: source.recorder.samples_written >= 100)
        recorder = source.stop_recording()
    finally:
        source.close()
    truth_bias_x = source.device.simulator.errors.gyro_bias_dps[0]
    assert recorder.paths == [path]
    log = open_log(path)
    assert log.header["calibration"]["host"]["gyro_offsets_dps"] == [0.5, 0.0, 0.0]
    first = log.read_all().gyro_dps[:25, 0]
    assert np.mean(first) == pytest.approx(
        truth_bias_x - 0.5, abs=0.1
    )  # the very first samples too


@BOTH_BACKENDS
def test_new_offsets_mid_recording_start_the_next_file_at_the_first_sample_they_apply_to(
    tmp_path, usb
):
    source = LiveSource(URL.format(usb=usb)).start()
    try:
        _wait(lambda: source.pull().time_s.size)
        path = source.record_to(tmp_path / "mid.csv", {"app_engine": "tuned"})
        _wait(lambda: source.recorder.samples_written >= 150)
        source.device.set_gyro_offsets([0.5, 0.0, 0.0])
        _wait(lambda: len(source.recorder.paths) == 2 and source.recorder.samples_written >= 400)
        recorder = source.stop_recording()
    finally:
        source.close()
    truth_bias_x = source.device.simulator.errors.gyro_bias_dps[0]
    assert recorder.paths == [path, tmp_path / "mid-2.csv"] and recorder.error is None
    parts = [open_log(p) for p in recorder.paths]
    for log, offset in zip(parts, (0.0, 0.5)):
        assert log.header["calibration"]["host"]["gyro_offsets_dps"] == [offset, 0.0, 0.0]
        assert log.header["app_engine"] == "tuned"  # what the window added is in every part
        gyro_x = log.read_all().gyro_dps[:, 0]
        # every sample of the part, in blocks of 25: each block's mean is bias − this offset
        block_means = gyro_x[: len(gyro_x) // 25 * 25].reshape(-1, 25).mean(axis=1)
        assert np.abs(block_means - (truth_bias_x - offset)).max() < 0.1
    assert parts[1].header["continues_from"] == "mid.csv"
    times = np.concatenate([log.read_all().time_s for log in parts])
    assert np.diff(times) == pytest.approx(0.004, abs=1e-6)  # one stream, cut once, nothing lost


def test_a_profile_change_that_leaves_the_samples_alone_also_starts_the_next_file(tmp_path):
    from imuscope.core.calibration.profiles import load_profile, save_profile

    source = LiveSource(URL.format(usb=0)).start()
    try:
        _wait(lambda: source.attach.profile_header is not None and source.pull().time_s.size)
        path = source.record_to(tmp_path / "latency.csv")
        _wait(lambda: source.recorder.samples_written >= 100)
        profile = load_profile(source.attach.profile_serial)
        profile.set_latency({"latency_samples": 5, "latency_ms": 20.0})
        save_profile(profile)
        assert source.reapply_profile()
        _wait(lambda: len(source.recorder.paths) == 2 and source.recorder.samples_written >= 200)
        assert not source.reapply_profile()  # applied again unchanged: same file
        recorder = source.stop_recording()
    finally:
        source.close()
    assert recorder.paths == [path, tmp_path / "latency-2.csv"]
    first, second = (open_log(p) for p in recorder.paths)
    assert "compass_latency_samples" not in first.header["profile"]
    assert second.header["profile"]["compass_latency_samples"] == 5
    assert second.header["continued_because"] == "the device's profile changed"
