"""A fake cython-hidapi module: the real hidapi driver path talks to fake 1056s at the report level.

:class:`FakeHidModule` has what the ``hid://`` transport uses of cython-hidapi, with its
behaviour: ``enumerate(vendor_id, product_id)`` → dicts (path, vendor_id, product_id,
serial_number, release_number = bcdDevice, manufacturer_string, product_string, usage_page,
usage, interface_number); ``device()`` → a handle with ``open``, ``open_path`` (``IOError("open
failed")`` for any refusal, as hidapi gives no reason), ``read(max_length, timeout_ms)`` (a list
of ints without a report-ID byte; ``[]`` on a time-out; ``IOError("read error")`` once unplugged),
``write(data)`` (first byte the report ID, which must be 0; -1 on failure, as hid_write returns),
``get_serial_number_string``, ``close``. ``ValueError("not open")`` before ``open``.

The devices behind it are :class:`~imuscope.core.devices.usb.fake_device.FakeUsbDevice` s: the same
reports in the real byte format, the same faults (time-outs, short and garbage reports, drops,
stalls, unplug and replug, a calibration packet that never comes), paced at 8 ms in
``realtime`` mode on any clock. Refused opens: ``faults.permission_denied`` (Linux: no udev rule
for the hidraw node) and ``faults.held_by_other`` (another program opened it exclusively).

``IMUSCOPE_HID_MODULE=imuscope.core.devices.usb.fake_hid:default_fake_hid`` plugs one still fake 1056 into
any imuscope process (``imuscope devices``, ``hid://``).
"""

from __future__ import annotations

import usb.core

from imuscope.core.devices.usb.fake_device import (
    PRODUCT_ID,
    VENDOR_ID,
    DroppedPacket,
    FakeUsbDevice,
    version_to_bcd,
)

HID_USAGE_PAGE_VENDOR = 0xFFA0  # the report descriptor's Usage Page (imuscope.core.devices.usb.hid)


class FakeHidModule:
    """Stands in for ``import hid``: any number of fake devices; the plugged ones are enumerated."""

    def __init__(self, devices=None):
        self.devices: list[FakeUsbDevice] = list(devices or [])
        self.open_handles = 0
        self.opens = 0  # successful opens, for the tests

    def add(self, device: FakeUsbDevice) -> FakeUsbDevice:
        self.devices.append(device)
        return device

    @staticmethod
    def path_of(device: FakeUsbDevice) -> bytes:
        """A node name that changes on replug, like /dev/hidrawN (a new device after a replug)."""
        return f"/fake/hidraw-{device.serial}-{device.generation}".encode()

    def enumerate(self, vendor_id: int = 0, product_id: int = 0) -> list[dict]:
        found = []
        for device in self.devices:
            if not device.plugged:
                continue
            if vendor_id and vendor_id != VENDOR_ID or product_id and product_id != PRODUCT_ID:
                continue
            found.append(
                {
                    "path": self.path_of(device),
                    "vendor_id": VENDOR_ID,
                    "product_id": PRODUCT_ID,
                    "serial_number": device.serial,
                    "release_number": version_to_bcd(device.version),
                    "manufacturer_string": "Phidgets Inc.",
                    "product_string": device.product,
                    "usage_page": HID_USAGE_PAGE_VENDOR,
                    "usage": 1,
                    "interface_number": 0,
                }
            )
        return found

    def device(self) -> FakeHidHandle:
        return FakeHidHandle(self)


class FakeHidHandle:
    """``hid.device()``: closed until ``open``/``open_path``."""

    def __init__(self, module: FakeHidModule):
        self.module = module
        self.fake: FakeUsbDevice | None = None
        self.generation = -1

    # --- opening ------------------------------------------------------------------------------
    def open(
        self, vendor_id: int = 0, product_id: int = 0, serial_number: str | None = None
    ) -> None:
        for info in self.module.enumerate(vendor_id, product_id):
            if serial_number is None or info["serial_number"] == serial_number:
                return self.open_path(info["path"])
        raise OSError("open failed")

    def open_path(self, path: bytes) -> None:
        for device in self.module.devices:
            if device.plugged and self.module.path_of(device) == path:
                if device.faults.permission_denied or device.faults.held_by_other:
                    raise OSError("open failed")
                self.fake, self.generation = device, device.generation
                self.module.open_handles += 1
                self.module.opens += 1
                return
        raise OSError("open failed")

    def _device(self) -> FakeUsbDevice:
        if self.fake is None:
            raise ValueError("not open")
        return self.fake

    def _present(self) -> bool:
        device = self._device()
        return device.plugged and device.generation == self.generation

    # --- reports ------------------------------------------------------------------------------
    def read(self, max_length: int, timeout_ms: int = 0) -> list[int]:
        device = self._device()
        if not self._present():
            raise OSError("read error")
        while True:
            try:
                data = device.produce(int(max_length), int(timeout_ms) or 10_000)
                break
            except usb.core.USBTimeoutError:
                return []
            except usb.core.USBError as exc:
                raise OSError("read error") from exc
            except DroppedPacket:
                continue
        return list(data[:max_length])

    def write(self, data) -> int:
        device = self._device()
        data = bytes(data)
        if not self._present() or not data or data[0] != 0:
            return -1  # gone, or a report ID this device does not have
        payload = data[1:]
        if len(payload) > device.output_report_bytes:
            return -1  # longer than the output report: the HID driver refuses it
        try:
            device.set_report(
                payload + bytes(device.output_report_bytes - len(payload))
            )  # padded, as Windows does
        except usb.core.USBError:
            return -1
        return len(data)

    def get_serial_number_string(self) -> str:
        device = self._device()
        if not self._present():
            raise OSError("read error")
        return device.serial

    def close(self) -> None:
        if self.fake is not None:
            self.fake = None
            self.module.open_handles -= 1


def default_fake_hid() -> FakeHidModule:
    """What ``IMUSCOPE_HID_MODULE`` can name: one still fake 1056, serial 301234, version 100."""
    return FakeHidModule([FakeUsbDevice(serial="301234", version=100)])


def fake_hid_with_1044() -> FakeHidModule:
    """A fake 1044 (version 402) next to a fake 1056 (serial 301235), seen through hidapi."""
    return FakeHidModule(
        [FakeUsbDevice(serial="500001", version=402), FakeUsbDevice(serial="301235")]
    )


def realtime_fake_hid() -> FakeHidModule:
    """One still fake 1056 (serial 301234) paced like the hardware, through the fake hid module."""
    return FakeHidModule(
        [FakeUsbDevice(serial="301234", version=100, realtime=True, keep_served=False)]
    )
