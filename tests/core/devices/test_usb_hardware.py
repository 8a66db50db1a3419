"""The same checks against a real PhidgetSpatial 1056 on both transports (set IMUSCOPE_HARDWARE=1
and attach one): ``usb://`` through pyusb and ``hid://`` through hidapi.

Lay the 1056 flat and still, face up, for the whole run. A transport that sees no 1056 is skipped
(hidapi not installed; on Windows/macOS pyusb without a WinUSB driver).
"""

from __future__ import annotations

import os
import time

import numpy as np
import pytest

pytestmark = pytest.mark.hardware

TRANSPORTS = ["usb", "hid"]  # pyusb, hidapi


def _real_1056_url(scheme: str):
    if os.environ.get("IMUSCOPE_HARDWARE") != "1":
        pytest.skip("hardware test: set IMUSCOPE_HARDWARE=1 and attach a PhidgetSpatial 1056")
    from imuscope.core.devices.usb import list_hid_devices, list_usb_devices

    devices = (list_usb_devices if scheme == "usb" else list_hid_devices)()
    if not devices:
        pytest.skip(
            f"hardware test: IMUSCOPE_HARDWARE=1 but {scheme}:// sees no PhidgetSpatial 1056"
        )
    return devices[0][0]


@pytest.fixture(params=TRANSPORTS, ids=["pyusb", "hidapi"])
def device(request):
    from imuscope.core.devices import open_device

    with open_device(_real_1056_url(request.param) + "?reconnect=0") as dev:
        yield dev


def _collect(device, seconds):
    from imuscope.core.samples import SampleBlock

    blocks, deadline = [], time.monotonic() + seconds
    while time.monotonic() < deadline:
        block = device.read(0.1)
        if block is not None:
            blocks.append(block)
    return SampleBlock.concat(blocks)


def test_attach_reads_calibration_and_identity(device):
    assert device.info.serial and int(device.info.firmware) < 300
    assert device.report_lengths.input_bytes == 61
    assert device.decoder.calibration is not None


def test_streams_250_samples_per_second_on_a_monotonic_4ms_timeline(device):
    block = _collect(device, 3.0)
    assert 650 <= len(block) <= 800
    assert np.all(np.diff(block.time_s) > 0)
    assert np.median(np.diff(block.time_s)) == pytest.approx(0.004)
    assert device.counters.bad_packets == 0


def test_still_and_flat_readings_are_plausible(device):
    block = _collect(device, 2.0)
    assert np.linalg.norm(block.acc_g[block.acc_valid].mean(axis=0)) == pytest.approx(1.0, abs=0.05)
    assert np.abs(block.gyro_dps[block.gyro_valid].mean(axis=0)).max() < 3.0
    field = np.linalg.norm(block.mag_gauss[block.mag_valid], axis=1).mean()
    assert 0.2 < field < 1.0  # the Earth's field plus the desk's iron
    assert device.counters.compass_dropouts < 0.05 * len(block)  # ~7 samples each second


def test_zero_gyro_on_a_still_device(device):
    _collect(device, 0.3)
    device.zero_gyro()
    block = _collect(device, 3.5)
    status, reason = device.gyro_zero_status
    assert status == "done", reason
    late = block.slice_time(block.time_s[0] + 2.5)
    assert np.abs(late.gyro_dps.mean(axis=0)).max() < 0.1


def test_data_interval_averaging(device):
    device.set_data_interval_ms(32)
    events = []
    deadline = time.monotonic() + 1.0
    while time.monotonic() < deadline:
        averaged = device.read_averaged(0.1)
        if averaged is not None:
            events.append(averaged)
    times = np.concatenate([e.time_s for e in events])
    assert np.allclose(np.diff(times), 0.032)


def test_both_transports_read_the_same_device_the_same_way():
    """pyusb, then hidapi, on one 1056: the same serial, factory calibration and resting readings."""
    from imuscope.core.devices import open_device

    seen = {}
    for scheme in TRANSPORTS:
        with open_device(_real_1056_url(scheme) + "?reconnect=0") as dev:
            seen[scheme] = (
                dev.info.serial,
                dev.decoder.calibration.as_dict(),
                _collect(dev, 1.0).acc_g.mean(axis=0),
            )
    (serial_u, calib_u, acc_u), (serial_h, calib_h, acc_h) = seen["usb"], seen["hid"]
    assert serial_u == serial_h and calib_u == calib_h
    assert np.allclose(acc_u, acc_h, atol=0.02)
