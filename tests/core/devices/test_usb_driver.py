"""The real driver through pyusb against the fake 1056 backend: attach, stream, faults, replug."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from imuscope.core.devices.usb.driver import Phidget1056Device, device_version
from imuscope.core.devices.usb.fake_backend import Fake1056Backend
from imuscope.core.devices.usb.fake_device import (
    FakeFaults,
    FakeUsbDevice,
    block_source,
    version_to_bcd,
)
from imuscope.core.devices.usb.raw_capture import open_capture, read_capture, replay_capture
from imuscope.core.errors import (
    DeviceError,
    DeviceNotFound,
    DevicePermissionDenied,
    UnsupportedDevice,
)
from imuscope.core.samples import SampleBlock

REPO = Path(__file__).resolve().parents[3]


def _simulated(seconds=4.0, seed=1, scenario="figure8", **errors):
    from imuscope.core.simulator import ErrorModel, simulate

    return simulate(scenario, duration_s=seconds, seed=seed, errors=ErrorModel(**errors))


def _fake(block=None, **kwargs):
    fake = FakeUsbDevice(block_source(block if block is not None else _simulated()), **kwargs)
    return Fake1056Backend([fake]), fake


def _drain(device, max_reads=10_000, until=None):
    blocks, events = [], []
    for _ in range(max_reads):
        block = device.read(0.05)
        events.extend(device.poll_events())
        if block is not None:
            blocks.append(block)
        if device.exhausted or (until is not None and until(blocks, events)):
            break
        if block is None and _all_served(device):
            break
    return SampleBlock.concat(blocks), events


def _all_served(device):
    backend = device.backend
    return (
        all(f.source_exhausted for f in backend.devices)
        if isinstance(backend, Fake1056Backend)
        else False
    )


# --- discovery and attach -----------------------------------------------------------------------


def test_version_from_bcd_device():
    assert device_version(0x0100) == 100  # the real 1056 reported bcdDevice 1.00
    assert device_version(0x020A) == 210  # low byte read as plain binary
    assert device_version(0x0001) == 100
    assert all(device_version(version_to_bcd(v)) == v for v in (100, 150, 200, 299, 300, 402, 510))


def test_attach_detaches_the_kernel_driver_and_sends_readcalib_in_an_output_report():
    backend, fake = _fake(output_report_bytes=8)
    with Phidget1056Device("usb://", backend=backend) as device:
        assert not fake.kernel_driver_bound
        assert fake.out_reports == [bytes([0x01]) + bytes(7)]  # length from the report descriptor
        assert device.report_lengths.input_bytes == 61 and device.report_lengths.output_bytes == 8
        assert device.info.serial == "301234" and device.info.firmware == "100"
        assert "factory" in device.info.calibration
        np.testing.assert_allclose(
            device.decoder.calibration.gyro_gain_pos, fake.calibration.gyro_gain_pos
        )


def test_output_report_length_follows_the_descriptor():
    backend, fake = _fake(output_report_bytes=4)
    with Phidget1056Device("usb://", backend=backend):
        assert fake.out_reports == [b"\x01\x00\x00\x00"]


def test_not_attached_and_wrong_serial():
    with pytest.raises(DeviceNotFound, match="no PhidgetSpatial 1056 is attached"):
        Phidget1056Device("usb://", backend=Fake1056Backend([])).open()
    backend, _ = _fake()
    with pytest.raises(DeviceNotFound, match=r"serial 999.*attached: 301234"):
        Phidget1056Device("usb://999", backend=backend, serial="999").open()


@pytest.mark.parametrize("version, model", [(300, "1042"), (402, "1044"), (510, "1044_1")])
def test_1042_and_1044_are_refused_by_name(version, model):
    backend, _ = _fake(version=version, serial="777")
    with pytest.raises(UnsupportedDevice) as info:
        Phidget1056Device("usb://", backend=backend).open()
    message = str(info.value)
    assert f"PhidgetSpatial {model}" in message and "not support" in message and "777" in message


def test_a_1056_next_to_a_1042_is_chosen_and_listed():
    from imuscope.core.devices.usb import list_usb_devices

    backend = Fake1056Backend(
        [
            FakeUsbDevice(serial="400001", version=300),
            FakeUsbDevice(block_source(_simulated(1.0)), serial="301234"),
        ]
    )
    listed = list_usb_devices(backend=backend)
    assert [url for url, _ in listed] == ["usb://301234"]
    assert "serial 301234, version 100" in listed[0][1]
    everything = list_usb_devices(include_unsupported=True, backend=backend)
    assert any("1042" in text and "not supported" in text for _, text in everything)
    with Phidget1056Device("usb://", backend=backend) as device:
        assert device.info.serial == "301234"


def test_listing_never_raises():
    from imuscope.core.devices.usb import list_usb_devices

    class Broken:
        def enumerate_devices(self):
            raise RuntimeError("libusb exploded")

    assert list_usb_devices(backend=Broken()) == []


def test_permission_denied_names_the_udev_rule():
    backend, _ = _fake(faults=FakeFaults(permission_denied=True))
    with pytest.raises(DevicePermissionDenied) as info:
        Phidget1056Device("usb://", backend=backend).open()
    message = str(info.value)
    assert "packaging/70-imuscope-phidget1056.rules" in message and "/etc/udev/rules.d" in message
    assert "udevadm" in message and "replug" in message


def test_no_calibration_packet_fails_after_about_a_second():
    backend, _ = _fake(faults=FakeFaults(no_calibration=True))
    device = Phidget1056Device("usb://", backend=backend, calibration_wait_s=0.3)
    start = time.monotonic()
    with pytest.raises(DeviceError, match="no calibration packet within 0.3 s after READCALIB"):
        device.open()
    assert time.monotonic() - start < 2.0


@pytest.mark.parametrize("version", [100, 250])
def test_stream_reproduces_the_readings_within_one_count(version):
    truth = _simulated(3.0, compass_dropouts=True, saturation=False)
    backend, fake = _fake(truth, version=version, seed=4)
    with Phidget1056Device("usb://", backend=backend) as device:
        assert device.decoder.neg_gain == (version >= 200)
        got, _ = _drain(device)
    sent = fake.delivered_samples()
    assert len(got) == len(sent) > 700
    acc, gyro, mag = device.decoder.converter.count_size()
    assert np.abs(got.acc_g - sent.acc_g).max() <= acc
    assert np.abs(got.gyro_dps - sent.gyro_dps).max() <= gyro
    known = sent.mag_valid
    assert np.array_equal(got.mag_valid, known)
    assert np.abs(got.mag_gauss[known] - sent.mag_gauss[known]).max() <= mag
    assert np.allclose(np.diff(got.time_s), 0.004) and got.time_s[0] == pytest.approx(0.004)
    assert device.counters.compass_dropouts == int(np.count_nonzero(~known)) > 0


def test_counter_wrap_and_1_2_3_samples_per_packet_through_usb():
    truth = _simulated(4.0)
    backend, fake = _fake(truth, samples_per_packet=[1, 2, 3, 0], counter_start_ms=65536 - 400)
    with Phidget1056Device("usb://", backend=backend) as device:
        got, _ = _drain(device)
    assert len(got) == len(fake.delivered_samples())
    assert np.allclose(np.diff(got.time_s), 0.004)  # straight across the 16-bit wrap
    assert device.counters.counter_gaps == 0


def test_saturation_is_flagged_through_usb():
    n = 50
    block = SampleBlock(
        time_s=np.arange(n) * 0.004,
        acc_g=np.tile([6.0, 0.0, 1.0], (n, 1)),
        gyro_dps=np.tile([0.0, 450.0, 0.0], (n, 1)),
        mag_gauss=np.tile([0.2, 4.5, 0.0], (n, 1)),
    )
    backend, _ = _fake(block)
    with Phidget1056Device("usb://", backend=backend) as device:
        got, _ = _drain(device)
    assert (
        len(got)
        and not got.acc_valid.any()
        and not got.gyro_valid.any()
        and not got.mag_valid.any()
    )
    assert got.acc_g[:, 0] == pytest.approx(5.1) and got.gyro_dps[:, 1] == pytest.approx(400.1)
    assert got.mag_gauss[:, 1] == pytest.approx(4.1)
    assert device.counters.saturated == len(got)


def test_timeouts_short_reads_garbage_and_drops_are_counted_and_survived():
    backend, fake = _fake(_simulated(3.0))
    with Phidget1056Device("usb://", backend=backend) as device:
        first = device.read(0.05)
        fake.schedule("timeout", 3)
        fake.schedule("short", 2)
        fake.schedule("garbage", 4)
        fake.schedule("drop", 1)
        rest, events = _drain(device)
    got = SampleBlock.concat([first, rest])
    assert device.counters.timeouts >= 3 and device.counters.short_reads == 2
    assert device.counters.bad_packets == 4
    # a short read and a dropped packet lose their samples; the counter tells how many
    first_used = next(
        i for i, (_, _, delivered) in enumerate(fake.served) if delivered
    )  # after calibration
    made = SampleBlock.concat([b for _, b, _ in fake.served[first_used:]])
    assert len(got) == len(fake.delivered_samples())
    assert (
        device.counters.lost_samples == len(made) - len(got) == 6
    )  # 2 short reads + 1 drop, 2 samples each
    assert device.counters.counter_gaps >= 1
    assert np.all(np.diff(got.time_s) > 0)
    assert not any(e.kind == "disconnected" for e in events)


def test_too_many_short_reads_in_a_row_is_a_disconnection():
    backend, fake = _fake(_simulated(3.0))
    with Phidget1056Device("usb://", backend=backend, reconnect=False) as device:
        fake.schedule("short", 40)
        _, events = _drain(device)
    assert device.exhausted and any(
        e.kind == "disconnected" and "short reads" in e.message for e in events
    )


def test_late_burst_is_counted():
    backend, fake = _fake(_simulated(2.0))
    with Phidget1056Device("usb://", backend=backend) as device:
        device.read(0.05)
        fake.schedule("stall", seconds=0.25)
        _drain(device)
    assert device.counters.late_packets >= 1


# --- unplug, replug ---------------------------------------------------------------------------


def test_unplug_mid_recording_loses_nothing_and_the_log_stays_valid(tmp_path):
    from imuscope.core.logs import open_log
    from imuscope.core.session.reader import ReaderThread
    from imuscope.core.session.recorder import Recorder

    truth = _simulated(6.0)
    backend, fake = _fake(truth)
    device = Phidget1056Device("usb://", backend=backend, reconnect=False)
    path = tmp_path / "unplugged.csv"

    class Unplugger:
        samples = 0

        def on_block(self, block):
            self.samples += len(block)
            if self.samples >= 500 and fake.plugged:
                fake.schedule("unplug")

    recorder = Recorder(path, {"device": "PhidgetSpatial 3/3/3 1056", "serial": "301234"})
    events = []

    class Events:
        def on_block(self, block):
            pass

        def on_event(self, event):
            events.append(event)

    reader = ReaderThread(device)
    for listener in (recorder, Unplugger(), Events()):
        reader.add_listener(listener)
    reader.start()
    assert reader.wait_finished(10.0)
    reader.stop()
    assert reader.error is None
    assert [e.kind for e in events].count("disconnected") == 1
    delivered = fake.delivered_samples()
    log = open_log(path).read_all()
    assert len(log) == len(delivered) == recorder.samples_written
    assert np.allclose(log.acc_g, delivered.acc_g, atol=device.decoder.converter.count_size()[0])
    assert np.all(np.diff(log.time_s) > 0)


def test_replug_resumes_with_a_monotonic_timeline_and_settings_kept():
    truth = _simulated(6.0)
    backend, fake = _fake(truth, counter_start_ms=50_000)
    with Phidget1056Device("usb://", backend=backend, replug_poll_s=0.02) as device:
        device.set_compass_correction([0.5, 0, 0, 0, 1, 1, 1, 0, 0, 0, 0, 0, 0])  # halves the field
        device.set_gyro_offsets([0.5, 0.0, 0.0])
        before, _ = _drain(device, until=lambda blocks, events: sum(map(len, blocks)) > 300)
        fake.unplug()
        gap, events = _drain(
            device, until=lambda blocks, events: any(e.kind == "disconnected" for e in events)
        )
        fake.replug(counter_start_ms=0)
        after, later = _drain(device, until=lambda blocks, events: sum(map(len, blocks)) > 300)
        kinds = [e.kind for e in events + later]
    assert kinds.count("disconnected") == 1 and kinds.count("reconnected") == 1
    assert device.counters.reconnects == 1
    timeline = SampleBlock.concat([before, gap, after]).time_s
    assert np.all(np.diff(timeline) > 0)
    assert len(fake.out_reports) == 2  # READCALIB again on the new attach
    # host-side settings still applied after the replug
    delivered = fake.delivered_samples()
    n = len(timeline)
    assert np.allclose(
        SampleBlock.concat([before, gap, after]).gyro_dps[:, 0],
        delivered.gyro_dps[:n, 0] - 0.5,
        atol=0.05,
    )
    known = delivered.mag_valid[:n]
    corrected = SampleBlock.concat([before, gap, after]).mag_gauss[known]
    assert np.allclose(corrected, 0.5 * delivered.mag_gauss[:n][known], atol=1e-3)


def test_no_reconnect_ends_the_stream():
    backend, fake = _fake(_simulated(2.0))
    with Phidget1056Device("usb://", backend=backend, reconnect=False) as device:
        device.read(0.05)
        fake.unplug()
        _, events = _drain(device)
    assert device.exhausted and [e.kind for e in events] == ["connected", "disconnected"]


# --- settings through the device --------------------------------------------------------------


def test_zero_gyro_through_the_device():
    truth = _simulated(5.0, scenario="rest")
    backend, _ = _fake(truth)
    with Phidget1056Device("usb://", backend=backend) as device:
        device.read(0.05)
        device.zero_gyro()
        got, events = _drain(device)
    status, reason = device.gyro_zero_status
    assert status == "done", reason
    late = got.slice_time(got.time_s[0] + 2.5)
    assert np.abs(late.gyro_dps.mean(axis=0)).max() < 0.02
    assert device.info.calibration["host"]["gyro_offsets_dps"] != [0.0, 0.0, 0.0]


def test_compass_correction_through_the_device_and_refusal():
    from imuscope.core.errors import CalibrationError

    backend, fake = _fake(_simulated(2.0))
    with Phidget1056Device("usb://", backend=backend) as device:
        with pytest.raises(CalibrationError, match="gain0"):
            device.set_compass_correction([0.5, 0, 0, 0, 20, 1, 1, 0, 0, 0, 0, 0, 0])
        device.set_compass_correction(
            {
                "magField": 0.5,
                "offset0": 0.1,
                "offset1": 0,
                "offset2": 0,
                "gain0": 1,
                "gain1": 1,
                "gain2": 1,
                "T0": 0,
                "T1": 0,
                "T2": 0,
                "T3": 0,
                "T4": 0,
                "T5": 0,
            }
        )
        got, _ = _drain(device)
    sent = fake.delivered_samples()
    known = sent.mag_valid
    assert np.allclose(got.mag_gauss[known, 0], 0.5 * (sent.mag_gauss[known, 0] - 0.1), atol=1e-3)


def test_read_averaged_uses_the_data_interval():
    backend, _ = _fake(_simulated(2.0))
    with Phidget1056Device("usb://?interval_ms=32", backend=backend, interval_ms=32) as device:
        events = [device.read_averaged(0.05) for _ in range(20)]
    events = SampleBlock.concat([e for e in events if e is not None])
    assert len(events) > 5 and np.allclose(np.diff(events.time_s), 0.032)
    with pytest.raises(DeviceError, match="steps of 8"):
        device.set_data_interval_ms(12)


# --- raw capture ----------------------------------------------------------------------------


def test_raw_capture_replays_exactly(tmp_path):
    truth = _simulated(4.0)
    backend, fake = _fake(truth, counter_start_ms=65000)
    capture = tmp_path / "capture.bin"
    with Phidget1056Device(
        "usb://", backend=backend, raw_path=capture, replug_poll_s=0.01
    ) as device:
        live = [device.read(0.05)]
        fake.schedule("garbage", 2)
        device.zero_gyro()
        device.set_compass_correction([0.5, 0.01, 0, 0, 2, 2, 2, 0, 0, 0, 0, 0, 0])
        live.append(_drain(device, until=lambda b, e: sum(map(len, b)) > 300)[0])
        fake.unplug()
        live.append(_drain(device, until=lambda b, e: any(x.kind == "disconnected" for x in e))[0])
        fake.replug()
        live.append(_drain(device)[0])
    live = SampleBlock.concat([b for b in live if b is not None])
    header, records = read_capture(capture)
    assert header["serial"] == "301234" and header["version"] == 100
    replayed = replay_capture(capture)
    assert np.array_equal(replayed.time_s, live.time_s)
    for name in ("acc_g", "gyro_dps", "mag_gauss"):
        assert np.array_equal(getattr(replayed, name), getattr(live, name), equal_nan=True), name
    with open_capture(capture) as replay_device:
        blocks = []
        while not replay_device.exhausted:
            block = replay_device.read()
            if block is not None:
                blocks.append(block)
        assert np.array_equal(SampleBlock.concat(blocks).time_s, live.time_s)
        assert replay_device.counters.bad_packets == 2


def test_capture_that_is_not_one_is_a_log_format_error(tmp_path):
    from imuscope.core.errors import LogFormatError

    path = tmp_path / "x.bin"
    path.write_bytes(b"hello")
    with pytest.raises(LogFormatError, match="not an imuscope raw capture"):
        read_capture(path)


# --- sim through USB, the registry and the CLI ------------------------------------------------


def test_sim_through_usb_runs_the_real_driver():
    from imuscope.core.devices.usb import open_sim_via_usb

    device = open_sim_via_usb("sim://?usb=1", scenario="rotate", seed=3, duration_s=2.0)
    with device:
        got, events = _drain(device)
    assert device.exhausted and events[-1].kind == "end"
    assert len(got) > 450 and np.allclose(np.diff(got.time_s), 0.004)
    assert isinstance(device, Phidget1056Device)


def test_usb_url_takes_its_query_parameters_and_the_backend_from_the_environment(monkeypatch):
    from imuscope.core.devices.registry import open_device

    monkeypatch.setenv(
        "IMUSCOPE_USB_BACKEND", "imuscope.core.devices.usb.fake_backend:default_fake_backend"
    )
    device = open_device("usb://301234?interval_ms=16&reconnect=0")
    with device:
        block = device.read(0.05)
        assert (
            device.info.serial == "301234"
            and device.info.data_interval_ms == 16
            and not device.reconnect
        )
        assert block is not None and np.allclose(block.acc_g.mean(axis=0), [0, 0, 1], atol=2e-3)


def test_a_usb_url_naming_a_backend_imports_nothing(tmp_path, monkeypatch):
    """``usb://?backend=MOD:ATTR`` would import and call any installed module named by a URL (a
    setup file, a link): refused before anything is imported, and the environment's backend is
    not used in its place."""
    from imuscope.core.devices.registry import open_device

    marker = tmp_path / "imported"
    (tmp_path / "url_payload.py").write_text(
        f"open({str(marker)!r}, 'w').close()\nmake = lambda: None\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv(
        "IMUSCOPE_USB_BACKEND", "imuscope.core.devices.usb.fake_backend:default_fake_backend"
    )
    for url in (
        "usb://?backend=url_payload:make",
        "usb://301234?interval_ms=16&backend=url_payload:make",
        "usb://?backend=imuscope.core.devices.usb.fake_backend:default_fake_backend",
    ):
        with pytest.raises(DeviceError, match="IMUSCOPE_USB_BACKEND"):
            open_device(url)
    assert not marker.exists() and "url_payload" not in sys.modules
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "app",
            "record",
            str(tmp_path / "x.csv"),
            "--seconds",
            "1",
            "--device",
            "usb://?backend=url_payload:make",
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
        env=dict(os.environ, PYTHONPATH=f"{REPO}:{tmp_path}"),
    )
    assert result.returncode == 2 and "cannot choose the USB backend" in result.stderr, (
        result.stderr
    )
    assert not marker.exists() and "Traceback" not in result.stderr


def test_imuscope_devices_lists_a_fake_1056_from_the_environment():
    env = dict(
        os.environ, IMUSCOPE_USB_BACKEND="imuscope.core.devices.usb.fake_backend:fake_1042_backend"
    )
    result = subprocess.run(
        [sys.executable, "-m", "app", "devices"],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    usb_lines = [line for line in result.stdout.splitlines() if line.startswith("usb://")]
    assert len(usb_lines) == 1 and "301234" in usb_lines[0] and "version 100" in usb_lines[0]
    assert "400001" not in result.stdout  # the 1042 is not offered


def test_imuscope_devices_without_usb_backend_is_quiet():
    env = dict(
        os.environ, IMUSCOPE_USB_BACKEND="imuscope.core.devices.usb.fake_backend:Fake1056Backend"
    )
    result = subprocess.run(
        [sys.executable, "-m", "app", "devices"],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 0 and "usb://" not in result.stdout and result.stderr == ""


def test_sim_through_usb_with_the_lead_call_signature_and_a_neg_gain_fake():
    from imuscope.core.devices.usb import open_sim_via_usb
    from imuscope.core.simulator import Simulator

    device = open_sim_via_usb(
        "sim://?usb=1", Simulator("walk", 2, 4.0), realtime=False, duration_s=1.0, version=250
    )
    with device:
        got, events = _drain(device)
    assert device.decoder.neg_gain and events[-1].kind == "end" and len(got) > 200


def test_close_releases_the_device_and_is_idempotent():
    backend, fake = _fake(_simulated(1.0))
    device = Phidget1056Device("usb://", backend=backend)
    device.open()
    device.read(0.05)
    assert backend.opened_handles == 1
    device.close()
    device.close()
    assert backend.opened_handles == 0 and not device.is_open


def test_backend_order_system_libusb_then_the_packaged_copy(monkeypatch):
    import imuscope.core.devices.usb as usb_package

    monkeypatch.delenv("IMUSCOPE_USB_BACKEND", raising=False)
    system, packaged = object(), object()
    monkeypatch.setattr(usb_package, "_system_libusb1", lambda: system)
    monkeypatch.setattr(usb_package, "_packaged_libusb1", lambda: packaged)
    assert usb_package.resolve_backend() is system
    monkeypatch.setattr(
        usb_package, "_system_libusb1", lambda: None
    )  # a fresh machine: no libusb installed
    assert usb_package.resolve_backend() is packaged

    def broken():
        raise OSError("libusb-1.0.so: cannot open shared object file")

    monkeypatch.setattr(usb_package, "_system_libusb1", broken)
    assert usb_package.resolve_backend() is packaged
