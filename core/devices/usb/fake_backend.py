"""A fake PhidgetSpatial 1056 as a pyusb backend: the real driver talks to it through pyusb.

:class:`Fake1056Backend` is a ``usb.backend.IBackend``: ``usb.core.find(backend=...)`` enumerates
its :class:`~imuscope.core.devices.usb.fake_device.FakeUsbDevice` s, presenting the 1056's descriptors
(device, configuration, HID interface with its HID descriptor, interrupt IN endpoint 0x81 of 61
bytes with bInterval 8, strings), answering GET_DESCRIPTOR for the 32-byte report descriptor,
passing SET_REPORT to the device and serving its interrupt IN packets. The device itself (its
packets, faults and clock) is :mod:`imuscope.core.devices.usb.fake_device`; this module is only what
pyusb sees of it: handles, claims, the kernel driver, stalls on bad requests.

``IMUSCOPE_USB_BACKEND=imuscope.core.devices.usb.fake_backend:default_fake_backend`` plugs one fake 1056
streaming a still device into any imuscope process (e.g. ``imuscope devices``).
"""

from __future__ import annotations

import array
import errno
from types import SimpleNamespace

import usb.backend
import usb.core

from imuscope.core.devices.usb import hid
from imuscope.core.devices.usb.fake_device import (
    PRODUCT_ID,
    VENDOR_ID,
    DroppedPacket,
    FakeUsbDevice,
    no_device_error,
    version_to_bcd,
)
from imuscope.core.devices.usb.packets import INPUT_REPORT_BYTES

ENDPOINT_IN = 0x81

# libusb error codes, with the errno pyusb's libusb1 backend attaches to them
_LIBUSB_ACCESS, _LIBUSB_BUSY, _LIBUSB_PIPE = -3, -6, -9


class _Handle:
    def __init__(self, device: FakeUsbDevice):
        self.device = device
        self.generation = device.generation

    def check(self) -> FakeUsbDevice:
        device = self.device
        if not device.plugged or device.generation != self.generation:
            raise no_device_error()
        return device


class Fake1056Backend(usb.backend.IBackend):
    """pyusb backend holding any number of fake devices (plugged ones are enumerated)."""

    def __init__(self, devices=None):
        super().__init__()
        self.devices: list[FakeUsbDevice] = list(devices or [])
        self.opened_handles = 0

    def add(self, device: FakeUsbDevice) -> FakeUsbDevice:
        self.devices.append(device)
        return device

    # --- enumeration and descriptors --------------------------------------------------------
    def enumerate_devices(self):
        return [device for device in self.devices if device.plugged]

    def get_parent(self, dev):
        return None

    def get_device_descriptor(self, dev: FakeUsbDevice):
        return SimpleNamespace(
            bLength=18,
            bDescriptorType=1,
            bcdUSB=0x0110,
            bDeviceClass=0,
            bDeviceSubClass=0,
            bDeviceProtocol=0,
            bMaxPacketSize0=8,
            idVendor=VENDOR_ID,
            idProduct=PRODUCT_ID,
            bcdDevice=version_to_bcd(dev.version),
            iManufacturer=1,
            iProduct=2,
            iSerialNumber=3,
            bNumConfigurations=1,
            address=dev.address,
            bus=1,
            port_number=1,
            port_numbers=(1,),
            speed=2,
        )  # 2 = full speed

    def get_configuration_descriptor(self, dev, config):
        if config != 0:
            raise IndexError(config)
        return SimpleNamespace(
            bLength=9,
            bDescriptorType=2,
            wTotalLength=34,
            bNumInterfaces=1,
            bConfigurationValue=1,
            iConfiguration=0,
            bmAttributes=0x80,
            bMaxPower=50,
            extra_descriptors=[],
        )

    def get_interface_descriptor(self, dev, intf, alt, config):
        if intf != 0 or alt != 0 or config != 0:
            raise IndexError((intf, alt, config))
        return SimpleNamespace(
            bLength=9,
            bDescriptorType=4,
            bInterfaceNumber=0,
            bAlternateSetting=0,
            bNumEndpoints=1,
            bInterfaceClass=3,
            bInterfaceSubClass=0,
            bInterfaceProtocol=0,
            iInterface=0,
            extra_descriptors=list(hid.hid_descriptor(len(dev.report_descriptor))),
        )

    def get_endpoint_descriptor(self, dev, ep, intf, alt, config):
        if ep != 0 or intf != 0 or alt != 0 or config != 0:
            raise IndexError((ep, intf, alt, config))
        return SimpleNamespace(
            bLength=7,
            bDescriptorType=5,
            bEndpointAddress=ENDPOINT_IN,
            bmAttributes=0x03,
            wMaxPacketSize=INPUT_REPORT_BYTES,
            bInterval=8,
            bRefresh=0,
            bSynchAddress=0,
            extra_descriptors=[],
        )

    # --- handles ------------------------------------------------------------------------------
    def open_device(self, dev: FakeUsbDevice):
        if not dev.plugged:
            raise no_device_error()
        if dev.faults.permission_denied:
            raise usb.core.USBError(
                "Access denied (insufficient permissions)", _LIBUSB_ACCESS, errno.EACCES
            )
        self.opened_handles += 1
        return _Handle(dev)

    def close_device(self, dev_handle):
        self.opened_handles -= 1

    def set_configuration(self, dev_handle, config_value):
        dev_handle.check()

    def get_configuration(self, dev_handle):
        dev_handle.check()
        return 1

    def set_interface_altsetting(self, dev_handle, intf, altsetting):
        dev_handle.check()

    def claim_interface(self, dev_handle, intf):
        device = dev_handle.check()
        if device.kernel_driver_bound or device.faults.held_by_other:
            raise usb.core.USBError("Resource busy", _LIBUSB_BUSY, errno.EBUSY)
        device._claimed = True

    def release_interface(self, dev_handle, intf):
        dev_handle.check()._claimed = False

    def is_kernel_driver_active(self, dev_handle, intf):
        return dev_handle.check().kernel_driver_bound

    def detach_kernel_driver(self, dev_handle, intf):
        dev_handle.check().kernel_driver_bound = False

    def attach_kernel_driver(self, dev_handle, intf):
        dev_handle.check().kernel_driver_bound = True

    def clear_halt(self, dev_handle, ep):
        dev_handle.check()

    def reset_device(self, dev_handle):
        dev_handle.check()

    # --- transfers ----------------------------------------------------------------------------
    def intr_read(self, dev_handle, ep, intf, buff, timeout):
        device = dev_handle.check()
        if ep != ENDPOINT_IN:
            raise usb.core.USBError("Pipe error", _LIBUSB_PIPE, errno.EPIPE)
        if not device._claimed:
            raise usb.core.USBError("Resource busy", _LIBUSB_BUSY, errno.EBUSY)
        size = len(buff) * buff.itemsize
        timeout = timeout if timeout else 10_000
        while True:
            try:
                data = device.produce(size, timeout)
                break
            except DroppedPacket:
                continue
        buff[: len(data)] = array.array("B", data)
        return len(data)

    def ctrl_transfer(self, dev_handle, bmRequestType, bRequest, wValue, wIndex, data, timeout):
        device = dev_handle.check()
        if bmRequestType == hid.REQUEST_TYPE_SET_REPORT and bRequest == hid.SET_REPORT:
            payload = bytes(data)
            if (
                wValue != hid.OUTPUT_REPORT << 8
                or wIndex != 0
                or len(payload) != device.output_report_bytes
            ):
                raise usb.core.USBError(
                    "Pipe error", _LIBUSB_PIPE, errno.EPIPE
                )  # a real HID device stalls
            device.set_report(payload)
            return len(payload)
        if bRequest == hid.GET_DESCRIPTOR and bmRequestType in (
            hid.REQUEST_TYPE_GET_INTERFACE_DESCRIPTOR,
            hid.REQUEST_TYPE_GET_DEVICE_DESCRIPTOR,
        ):
            kind, index = wValue >> 8, wValue & 0xFF
            if (
                kind == hid.REPORT_DESCRIPTOR_TYPE
                and bmRequestType == hid.REQUEST_TYPE_GET_INTERFACE_DESCRIPTOR
            ):
                reply = device.report_descriptor
            elif kind == hid.STRING_DESCRIPTOR_TYPE:
                strings = {1: "Phidgets Inc.", 2: device.product, 3: device.serial, 4: device.label}
                if index == 0:
                    reply = bytes([4, 3, 0x09, 0x04])  # LANGID en-US
                elif index in strings:
                    text = strings[index].encode("utf-16-le")
                    reply = bytes([2 + len(text), 3]) + text
                else:
                    raise usb.core.USBError("Pipe error", _LIBUSB_PIPE, errno.EPIPE)
            else:
                raise usb.core.USBError("Pipe error", _LIBUSB_PIPE, errno.EPIPE)
            n = min(len(reply), len(data) * data.itemsize)
            data[:n] = array.array("B", reply[:n])
            return n
        raise usb.core.USBError("Pipe error", _LIBUSB_PIPE, errno.EPIPE)


def default_fake_backend() -> Fake1056Backend:
    """The backend ``IMUSCOPE_USB_BACKEND`` can name: one still fake 1056, serial 301234, version 100."""
    return Fake1056Backend([FakeUsbDevice(serial="301234", version=100)])


def fake_1042_backend() -> Fake1056Backend:
    """A fake 1042 (version 300) next to a fake 1056: the 1042 must be refused, the 1056 listed."""
    return Fake1056Backend(
        [FakeUsbDevice(serial="400001", version=300), FakeUsbDevice(serial="301234")]
    )


def realtime_fake_backend() -> Fake1056Backend:
    """One still fake 1056 (serial 301234) paced like the hardware: a report every 8 ms of real time
    (``IMUSCOPE_HARDWARE=1`` with this backend dry-runs tests/core/devices/test_usb_hardware.py)."""
    return Fake1056Backend(
        [FakeUsbDevice(serial="301234", version=100, realtime=True, keep_served=False)]
    )
