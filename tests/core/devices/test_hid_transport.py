"""The 1056 driver through hidapi (``hid://``) against the fake hid module, beside pyusb on the same fake.

The behaviour both transports share is tested on both (parametrised over ``transport``); what
only hidapi does (report-ID byte, "open failed", hidraw permissions) is tested on its own.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from imuscope.core.devices.usb.driver import Phidget1056Device
from imuscope.core.devices.usb.fake_backend import Fake1056Backend
from imuscope.core.devices.usb.fake_device import (
    FakeFaults,
    FakeUsbDevice,
    SimulatedClock,
    block_source,
)
from imuscope.core.devices.usb.fake_hid import FakeHidModule
from imuscope.core.devices.usb.hidapi_transport import HidapiTransport
from imuscope.core.devices.usb.packets import parse_data_packet
from imuscope.core.errors import (
    DeviceError,
    DeviceInUse,
    DeviceNotFound,
    DevicePermissionDenied,
    UnsupportedDevice,
)
from imuscope.core.samples import SampleBlock

REPO = Path(__file__).resolve().parents[3]
TRANSPORTS = pytest.mark.parametrize("transport", ["pyusb", "hidapi"])


def _simulated(seconds=3.0, seed=1, scenario="figure8", **errors):
    from imuscope.core.simulator import ErrorModel, simulate

    return simulate(scenario, duration_s=seconds, seed=seed, errors=ErrorModel(**errors))


def _device(transport: str, fakes, **kwargs) -> Phidget1056Device:
    """The real driver on ``fakes`` through the fake pyusb backend or the fake hid module."""
    if transport == "pyusb":
        return Phidget1056Device("usb://", backend=Fake1056Backend(fakes), **kwargs)
    return Phidget1056Device("hid://", transport=HidapiTransport(FakeHidModule(fakes)), **kwargs)


def _fake(block=None, **kwargs) -> FakeUsbDevice:
    return FakeUsbDevice(block_source(block if block is not None else _simulated()), **kwargs)


def _drain(device, fakes, max_reads=10_000, until=None):
    blocks, events = [], []
    for _ in range(max_reads):
        block = device.read(0.05)
        events.extend(device.poll_events())
        if block is not None:
            blocks.append(block)
        if device.exhausted or (until is not None and until(blocks, events)):
            break
        if block is None and all(f.source_exhausted for f in fakes):
            break
    return SampleBlock.concat(blocks), events


# --- the fake hid module itself: cython-hidapi's behaviour -------------------------------------


def test_fake_hid_reports_are_61_bytes_without_a_report_id_in_the_1056_format():
    fake = _fake(samples_per_packet=2)
    module = FakeHidModule([fake])
    (info,) = module.enumerate(0x06C2, 0x0033)
    assert info["serial_number"] == "301234" and info["release_number"] == 0x0100
    assert module.enumerate(0x06C2, 0x0034) == []
    handle = module.device()
    with pytest.raises(ValueError, match="not open"):
        handle.read(61, 10)
    handle.open_path(info["path"])
    assert handle.write(b"\x00\x01") == 2  # report ID 0, then READCALIB
    reports = [bytes(handle.read(61, 100)) for _ in range(6)]
    assert all(len(r) == 61 for r in reports)
    assert [r[0] for r in reports] == [
        0x00,
        0x00,
        0x00,
        0x80,
        0x00,
        0x00,
    ]  # data, then the calibration packet
    counters = [parse_data_packet(r)[0].counter_ms for r in reports if r[0] == 0]
    assert np.all(np.diff(counters) == 8)  # 2 samples of 4 ms in each report
    assert handle.write(b"\x01\x01") == -1  # a report ID the 1056 does not have
    fake.unplug()
    with pytest.raises(OSError, match="read error"):
        handle.read(61, 10)
    handle.close()
    handle.close()
    assert module.open_handles == 0


# --- attach ----------------------------------------------------------------------------------


def test_attach_through_hidapi_sends_readcalib_by_write_and_reads_the_calibration():
    fake = _fake()
    with _device("hidapi", [fake]) as device:
        assert fake.out_reports == [bytes([0x01]) + bytes(7)]
        assert device.report_lengths.input_bytes == 61 and device.report_lengths.output_bytes == 8
        assert (
            device.info.serial == "301234"
            and device.info.firmware == "100"
            and device.info.kind == "usb"
        )
        assert device.info.url == "hid://" and device.transport.name == "hidapi"
        np.testing.assert_allclose(
            device.decoder.calibration.gyro_gain_pos, fake.calibration.gyro_gain_pos
        )


def test_a_device_refusing_8_output_bytes_gets_the_command_byte_alone():
    fake = _fake(output_report_bytes=4)  # the system pads it to the device's own output length
    with _device("hidapi", [fake]) as device:
        assert fake.out_reports == [b"\x01\x00\x00\x00"] and device.decoder.calibration is not None


@TRANSPORTS
def test_nothing_attached_and_a_wrong_serial(transport):
    with pytest.raises(DeviceNotFound, match="no PhidgetSpatial 1056 is attached"):
        _device(transport, []).open()
    with pytest.raises(DeviceNotFound, match=r"serial 999 .*attached: 301234"):
        _device(transport, [_fake()], serial="999").open()


@TRANSPORTS
@pytest.mark.parametrize("version, model", [(300, "1042"), (402, "1044"), (510, "1044_1")])
def test_1042_and_1044_are_refused_by_name(transport, version, model):
    with pytest.raises(UnsupportedDevice) as info:
        _device(transport, [_fake(version=version, serial="777")]).open()
    message = str(info.value)
    assert f"PhidgetSpatial {model}" in message and "not support" in message and "777" in message


@TRANSPORTS
def test_a_1056_next_to_a_1044_is_the_one_opened(transport):
    fakes = [FakeUsbDevice(serial="500001", version=402), _fake(serial="301235")]
    with _device(transport, fakes) as device:
        assert device.info.serial == "301235"


@TRANSPORTS
def test_another_program_holding_the_device_is_named_with_what_to_close(transport):
    with pytest.raises(DeviceInUse) as info:
        _device(transport, [_fake(faults=FakeFaults(held_by_other=True))]).open()
    message = str(info.value)
    assert "in use by another program" in message and transport in message
    assert "Phidget Control Panel" in message and "other imuscope" in message


def test_hidraw_permission_refusal_names_the_udev_rule():
    fake = _fake(faults=FakeFaults(permission_denied=True))
    transport = HidapiTransport(
        FakeHidModule([fake]), node_access=lambda path: False
    )  # the node is root's
    with pytest.raises(DevicePermissionDenied) as info:
        Phidget1056Device("hid://", transport=transport).open()
    message = str(info.value)
    assert (
        "permission denied" in message
        and "hidraw" in message
        and "rules" in message
        and "udevadm" in message
    )


def test_a_device_gone_between_enumeration_and_open_is_not_found():
    fake = _fake()
    module = FakeHidModule([fake])
    transport = HidapiTransport(module)
    (candidate,) = transport.candidates()
    fake.unplug()
    with pytest.raises(DeviceNotFound, match="went away"):
        transport.connect(candidate)


@TRANSPORTS
def test_no_calibration_packet_fails(transport):
    device = _device(
        transport, [_fake(faults=FakeFaults(no_calibration=True))], calibration_wait_s=0.2
    )
    with pytest.raises(DeviceError, match="no calibration packet within 0.2 s after READCALIB"):
        device.open()


# --- streaming -------------------------------------------------------------------------------


@TRANSPORTS
@pytest.mark.parametrize("version", [100, 250])
def test_stream_reproduces_the_readings_within_one_count(transport, version):
    truth = _simulated(3.0, compass_dropouts=True, saturation=False)
    fake = _fake(truth, version=version, seed=4)
    with _device(transport, [fake]) as device:
        assert device.decoder.neg_gain == (version >= 200)
        got, _ = _drain(device, [fake])
    sent = fake.delivered_samples()
    assert len(got) == len(sent) > 700
    acc, gyro, mag = device.decoder.converter.count_size()
    assert np.abs(got.acc_g - sent.acc_g).max() <= acc
    assert np.abs(got.gyro_dps - sent.gyro_dps).max() <= gyro
    assert np.array_equal(got.mag_valid, sent.mag_valid)
    assert np.abs(got.mag_gauss[sent.mag_valid] - sent.mag_gauss[sent.mag_valid]).max() <= mag
    assert np.allclose(np.diff(got.time_s), 0.004)


def test_both_transports_give_the_same_samples_from_the_same_reports():
    truth = _simulated(2.0, compass_dropouts=True)
    outputs = []
    for transport in ("pyusb", "hidapi"):
        fake = _fake(truth, seed=7)
        with _device(transport, [fake]) as device:
            device.set_gyro_offsets([0.25, -0.5, 0.0])
            outputs.append(_drain(device, [fake])[0])
    pyusb, hidapi = outputs
    assert len(pyusb) == len(hidapi) > 400
    for name in ("time_s", "acc_g", "gyro_dps", "mag_gauss"):
        assert np.array_equal(getattr(pyusb, name), getattr(hidapi, name), equal_nan=True), name


@TRANSPORTS
def test_timeouts_short_reads_garbage_and_drops_are_counted_and_survived(transport):
    fake = _fake(_simulated(3.0))
    with _device(transport, [fake]) as device:
        first = device.read(0.05)
        fake.schedule("timeout", 3)
        fake.schedule("short", 2)
        fake.schedule("garbage", 4)
        fake.schedule("drop", 1)
        rest, events = _drain(device, [fake])
    got = SampleBlock.concat([first, rest])
    assert (
        device.counters.timeouts >= 3
        and device.counters.short_reads == 2
        and device.counters.bad_packets == 4
    )
    assert len(got) == len(fake.delivered_samples())
    assert device.counters.lost_samples == 6  # 2 short reads + 1 drop, 2 samples each
    assert np.all(np.diff(got.time_s) > 0) and not any(e.kind == "disconnected" for e in events)


@TRANSPORTS
def test_too_many_short_reads_in_a_row_is_a_disconnection(transport):
    fake = _fake(_simulated(3.0))
    with _device(transport, [fake], reconnect=False) as device:
        fake.schedule("short", 40)
        _, events = _drain(device, [fake])
    assert device.exhausted and any(
        e.kind == "disconnected" and "short reads" in e.message for e in events
    )


# --- unplug, replug --------------------------------------------------------------------------


@TRANSPORTS
def test_unplug_and_replug_resume_on_one_timeline_with_the_settings_kept(transport):
    fake = _fake(_simulated(6.0), counter_start_ms=50_000)
    with _device(transport, [fake], replug_poll_s=0.02) as device:
        device.set_compass_correction([0.5, 0, 0, 0, 1, 1, 1, 0, 0, 0, 0, 0, 0])  # halves the field
        device.set_gyro_offsets([0.5, 0.0, 0.0])
        before, _ = _drain(device, [fake], until=lambda blocks, events: sum(map(len, blocks)) > 300)
        fake.schedule("unplug")
        gap, events = _drain(
            device, [fake], until=lambda b, e: any(x.kind == "disconnected" for x in e)
        )
        fake.replug(counter_start_ms=0)
        after, later = _drain(
            device, [fake], until=lambda blocks, events: sum(map(len, blocks)) > 300
        )
    kinds = [e.kind for e in events + later]
    assert kinds.count("disconnected") == 1 and kinds.count("reconnected") == 1
    assert any("unplugged" in e.message for e in events if e.kind == "disconnected")
    assert len(fake.out_reports) == 2  # READCALIB again on the new attach
    got = SampleBlock.concat([before, gap, after])
    assert np.all(np.diff(got.time_s) > 0)
    delivered = fake.delivered_samples()
    n = len(got)
    assert np.allclose(got.gyro_dps[:, 0], delivered.gyro_dps[:n, 0] - 0.5, atol=0.05)
    known = delivered.mag_valid[:n]
    assert np.allclose(got.mag_gauss[known], 0.5 * delivered.mag_gauss[:n][known], atol=1e-3)


def test_hid_handle_is_closed_on_unplug_and_on_close():
    fake = _fake(_simulated(2.0))
    module = FakeHidModule([fake])
    device = Phidget1056Device("hid://", transport=HidapiTransport(module), reconnect=False)
    device.open()
    assert module.open_handles == 1
    fake.unplug()
    _drain(device, [fake])
    assert device.exhausted and module.open_handles == 0
    device.close()
    device.close()
    assert module.open_handles == 0


# --- paced at 8 ms on a simulated clock ------------------------------------------------------


def test_reports_paced_every_8_ms_arrive_as_a_4_ms_stream_on_the_host_clock(tmp_path):
    from imuscope.core.devices.usb.raw_capture import KIND_IN, read_capture

    clock = SimulatedClock()
    fake = FakeUsbDevice(
        block_source(_simulated(20.0)), realtime=True, clock=clock, keep_served=False
    )
    capture = tmp_path / "paced.bin"  # every report with its host arrival time
    device = Phidget1056Device(
        "hid://", transport=HidapiTransport(FakeHidModule([fake])), clock=clock, raw_path=capture
    )
    blocks = []
    with device:
        attached = clock.monotonic()
        while clock.monotonic() - attached < 10.0:
            block = device.read(0.1)
            if block is not None:
                blocks.append(block)
    got = SampleBlock.concat(blocks)
    assert abs(len(got) - 2500) <= 10  # 10 s of host time at 250 samples/s
    assert device.counters.lost_samples == 0 and device.counters.counter_gaps == 0
    assert device.counters.late_packets == 0 and fake.samples_delivered == len(got)
    assert np.allclose(np.diff(got.time_s), 0.004)
    _, records = read_capture(capture)
    arrivals = np.array(
        [host for host, kind, payload in records if kind == KIND_IN and payload[0] == 0]
    )
    assert len(arrivals) > 1000 and np.allclose(np.diff(arrivals), 0.008, atol=1e-6)


# --- URLs, the bare "usb" choice, imuscope devices -------------------------------------------


def test_hid_url_with_the_fake_module_from_the_environment(monkeypatch):
    from imuscope.core.devices.registry import open_device

    monkeypatch.setenv("IMUSCOPE_HID_MODULE", "imuscope.core.devices.usb.fake_hid:default_fake_hid")
    device = open_device("hid://301234?interval_ms=16&reconnect=0")
    with device:
        block = device.read(0.05)
        assert (
            device.info.serial == "301234"
            and device.info.data_interval_ms == 16
            and not device.reconnect
        )
        assert block is not None and np.allclose(block.acc_g.mean(axis=0), [0, 0, 1], atol=2e-3)
    with pytest.raises(DeviceNotFound, match=r"serial 999 .*hidapi.*attached: 301234"):
        open_device("hid://999").open()


def test_a_hid_url_cannot_name_a_module_to_import(monkeypatch):
    from imuscope.core.devices.registry import open_device

    monkeypatch.delenv("IMUSCOPE_HID_MODULE", raising=False)
    with pytest.raises(DeviceError, match=r"cannot choose the USB backend.*IMUSCOPE_HID_MODULE"):
        open_device("hid://?backend=os:getcwd")


@pytest.mark.parametrize("platform, first", [("linux", "usb"), ("win32", "hid"), ("darwin", "hid")])
def test_a_bare_usb_chooses_by_platform_then_the_other_transport(platform, first):
    from imuscope.core.devices.usb.choice import choose

    second = "hid" if first == "usb" else "usb"
    one = [(f"{first}://1", "a 1056")]
    other = [(f"{second}://2", "a 1056")]
    assert choose(platform, {first: one, second: other}).scheme == first
    assert choose(platform, {first: [], second: other}).scheme == second
    nothing = choose(platform, {first: [], second: []})
    assert nothing.scheme == first and "sees no 1056" in nothing.reason


def test_hid_listing_never_raises():
    from imuscope.core.devices.usb import list_hid_devices

    class Broken:
        def enumerate(self, vendor_id=0, product_id=0):
            raise OSError("hidapi exploded")

        def device(self):
            raise OSError("no")

    assert list_hid_devices(module=Broken()) == []
    listed = list_hid_devices(
        include_unsupported=True,
        module=FakeHidModule(
            [FakeUsbDevice(serial="500001", version=402), FakeUsbDevice(serial="301235")]
        ),
    )
    assert [url for url, _ in listed] == ["hid://500001", "hid://301235"]
    assert "1044" in listed[0][1] and "not supported" in listed[0][1]


def _imuscope(args, tmp_path, **env):
    environment = dict(os.environ, IMUSCOPE_CONFIG_DIR=str(tmp_path / "config"), **env)
    return subprocess.run(
        [sys.executable, "-m", "app", *args],
        check=False,
        cwd=REPO,
        env=environment,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_imuscope_devices_lists_each_transport_and_what_a_bare_usb_uses(tmp_path):
    both = _imuscope(
        ["devices"],
        tmp_path,
        IMUSCOPE_USB_BACKEND="imuscope.core.devices.usb.fake_backend:default_fake_backend",
        IMUSCOPE_HID_MODULE="imuscope.core.devices.usb.fake_hid:fake_hid_with_1044",
    )
    assert both.returncode == 0, both.stderr
    lines = both.stdout.splitlines()
    assert any(line.startswith("usb://301234") and "(pyusb)" in line for line in lines)
    assert any(line.startswith("hid://301235") and "(hidapi)" in line for line in lines)
    assert "500001" not in both.stdout  # the 1044 is not offered
    assert (
        "# a bare usb (--device usb, the app's device picker) uses pyusb" in both.stdout
    )  # Linux's first choice
    only_hid = _imuscope(
        ["devices", "--json"],
        tmp_path,
        IMUSCOPE_USB_BACKEND="imuscope.core.devices.usb.fake_backend:Fake1056Backend",
        IMUSCOPE_HID_MODULE="imuscope.core.devices.usb.fake_hid:default_fake_hid",
    )
    listing = json.loads(only_hid.stdout)
    assert listing["bare_usb"]["transport"] == "hidapi" and listing["transports"]["hid"][
        "serials"
    ] == ["301234"]
    assert listing["transports"]["usb"]["serials"] == []


def test_record_with_a_bare_usb_falls_back_to_hidapi_when_pyusb_sees_nothing(tmp_path):
    out = tmp_path / "log.csv"
    result = _imuscope(
        ["record", str(out), "--seconds", "0.5", "--device", "usb"],
        tmp_path,
        IMUSCOPE_USB_BACKEND="imuscope.core.devices.usb.fake_backend:Fake1056Backend",
        IMUSCOPE_HID_MODULE="imuscope.core.devices.usb.fake_hid:default_fake_hid",
    )
    assert result.returncode == 0, result.stderr
    from imuscope.core.logs import open_log

    log = open_log(out)
    assert str(log.header.get("source", "")).startswith("hid://")
    assert len(log.read_all()) >= 100


def test_pyusb_gives_the_device_back_to_the_kernel_hid_driver_on_close():
    fake = _fake(_simulated(1.0))
    with _device("pyusb", [fake]) as device:
        device.read(0.05)
        assert not fake.kernel_driver_bound  # detached while imuscope reads it through libusb
    assert fake.kernel_driver_bound  # so hid:// and other programs find its hidraw node again


def test_the_udev_rule_opens_the_hidraw_node_as_well_as_the_usb_device():
    (rule,) = (REPO / "packaging").glob("*imuscope-phidget1056.rules")
    lines = [
        line for line in rule.read_text().splitlines() if line.strip() and not line.startswith("#")
    ]
    subsystems = {
        line.split('SUBSYSTEM=="', 1)[1].split('"', 1)[0]
        for line in lines
        if 'SUBSYSTEM=="' in line
    }
    assert subsystems == {"usb", "hidraw"}
    hidraw = next(line for line in lines if 'SUBSYSTEM=="hidraw"' in line)
    assert (
        'KERNEL=="hidraw*"' in hidraw
        and 'ATTRS{idVendor}=="06c2"' in hidraw
        and 'TAG+="uaccess"' in hidraw
    )


def test_a_raw_capture_through_hidapi_replays_exactly(tmp_path):
    from imuscope.core.devices.usb.raw_capture import read_capture, replay_capture

    fake = _fake(_simulated(3.0), counter_start_ms=65000)
    capture = tmp_path / "hid.bin"
    with _device("hidapi", [fake], raw_path=capture, replug_poll_s=0.01) as device:
        device.set_compass_correction([0.5, 0.01, 0, 0, 2, 2, 2, 0, 0, 0, 0, 0, 0])
        live = [_drain(device, [fake], until=lambda b, e: sum(map(len, b)) > 300)[0]]
        fake.unplug()
        live.append(
            _drain(device, [fake], until=lambda b, e: any(x.kind == "disconnected" for x in e))[0]
        )
        fake.replug()
        live.append(_drain(device, [fake])[0])
    live = SampleBlock.concat(live)
    header, _ = read_capture(capture)
    assert (
        header["transport"] == "hidapi"
        and header["source"] == "hid://"
        and header["serial"] == "301234"
    )
    replayed = replay_capture(capture)
    for name in ("time_s", "acc_g", "gyro_dps", "mag_gauss"):
        assert np.array_equal(getattr(replayed, name), getattr(live, name), equal_nan=True), name
