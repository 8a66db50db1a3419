"""The ``usb://`` transport: the 1056 through pyusb and libusb (spec phidget1056-usb.md §1.4, §1.5).

Attach: detach the kernel's HID driver from interface 0 if it is bound, claim interface 0, read
the report descriptor (GET_DESCRIPTOR 0x22) for the report lengths; output reports go by HID
SET_REPORT on the control pipe (the 1056 has no OUT endpoint), input reports by interrupt IN on
0x81. libusb's errors become the project's: access (-3 / EACCES) → permission denied with the udev
rule, busy (-6 / EBUSY) → another program holds the interface, no device (-4 / ENODEV) → gone.
"""

from __future__ import annotations

import errno
import sys

import usb.core
import usb.util

from imuscope.core.devices.usb import hid
from imuscope.core.devices.usb.transport import (
    PRODUCT_ID,
    VENDOR_ID,
    Candidate,
    Connection,
    Transport,
    TransportLost,
    device_version,
)
from imuscope.core.errors import DeviceError, DeviceInUse, DeviceNotFound, DevicePermissionDenied

INTERFACE = 0
ENDPOINT_IN = 0x81
INPUT_REPORT_BYTES = 61
DEFAULT_OUTPUT_REPORT_BYTES = 8
_LIBUSB_ACCESS, _LIBUSB_NO_DEVICE, _LIBUSB_BUSY, _LIBUSB_NOT_SUPPORTED = -3, -4, -6, -12


def _udev_rule() -> str:
    from imuscope.core.devices.usb.driver import UDEV_RULE

    return UDEV_RULE


def permission_hint() -> str:
    """What to do about a refused open on this platform."""
    if sys.platform.startswith("linux"):
        from imuscope.core.devices.usb.driver import PERMISSION_HINT

        return PERMISSION_HINT
    return (
        "on Windows and macOS the system's HID driver owns the 1056 and libusb cannot take it: use hid:// "
        "(a bare --device usb picks it on this system)"
    )


def in_use_message(where: str, transport: str) -> str:
    """The error text when another program holds the 1056 (the same advice on every transport)."""
    return (
        f"the PhidgetSpatial 1056 ({where}) is in use by another program, so {transport} cannot open it: "
        "close the Phidget Control Panel and any program using the Phidget libraries (phidget21/phidget22, "
        "the Phidget Network Server), and any other imuscope using the device, then try again"
    )


def _errno(exc: BaseException) -> int | None:
    return getattr(exc, "errno", None)


def is_unplug(exc: BaseException) -> bool:
    return (
        _errno(exc) == errno.ENODEV or getattr(exc, "backend_error_code", None) == _LIBUSB_NO_DEVICE
    )


def is_permission(exc: BaseException) -> bool:
    return (
        _errno(exc) in (errno.EACCES, errno.EPERM)
        or getattr(exc, "backend_error_code", None) == _LIBUSB_ACCESS
    )


def is_busy(exc: BaseException) -> bool:
    return _errno(exc) == errno.EBUSY or getattr(exc, "backend_error_code", None) == _LIBUSB_BUSY


def permission_message(where: str) -> str:
    return f"permission denied opening the PhidgetSpatial 1056 ({where}); {permission_hint()}"


def where(dev) -> str:
    return f"USB {VENDOR_ID:04x}:{PRODUCT_ID:04x}, bus {getattr(dev, 'bus', '?')} address {getattr(dev, 'address', '?')}"


def find_candidates(backend) -> list:
    """pyusb devices on 06c2:0033 (any model). DeviceNotFound when pyusb has no usable libusb."""
    try:
        return list(
            usb.core.find(find_all=True, idVendor=VENDOR_ID, idProduct=PRODUCT_ID, backend=backend)
        )
    except usb.core.NoBackendError as exc:
        raise DeviceNotFound(
            "no libusb available to pyusb: install libusb-package (pip) or the system libusb"
        ) from exc
    except usb.core.USBError as exc:
        raise DeviceError(f"USB enumeration failed: {exc}") from exc


def read_serial(dev) -> str:
    """The serial number string (may open the device; raises usb.core.USBError / ValueError)."""
    return (usb.util.get_string(dev, dev.iSerialNumber) or "").strip()


def release(dev) -> None:
    """Give the device back (errors ignored: it may already be gone)."""
    if dev is None:
        return
    try:
        usb.util.release_interface(dev, INTERFACE)
    except (usb.core.USBError, ValueError, NotImplementedError):
        pass
    try:
        usb.util.dispose_resources(dev)
    except (usb.core.USBError, ValueError):
        pass


def attach_error(exc: usb.core.USBError, place: str) -> DeviceError:
    """libusb's refusal while attaching, as the error that says what to do."""
    if is_permission(exc):
        return DevicePermissionDenied(permission_message(place))
    if is_busy(exc):
        return DeviceInUse(in_use_message(place, "pyusb"))
    if is_unplug(exc):
        return DeviceNotFound(f"the PhidgetSpatial 1056 ({place}) went away while attaching")
    if getattr(
        exc, "backend_error_code", None
    ) == _LIBUSB_NOT_SUPPORTED and not sys.platform.startswith("linux"):
        return DeviceError(
            f"cannot attach the PhidgetSpatial 1056 ({place}) through libusb: {exc}; {permission_hint()}"
        )
    return DeviceError(f"cannot attach the PhidgetSpatial 1056 ({place}): {exc}")


class PyUsbConnection(Connection):
    """kernel_driver_detached: give interface 0 back to the kernel's HID driver on close, so its
    hidraw node (hid://, other programs) comes back without a replug."""

    def __init__(
        self,
        dev,
        report_lengths: hid.ReportLengths,
        serial: str,
        place: str,
        kernel_driver_detached: bool = False,
    ):
        self.dev = dev
        self.report_lengths = report_lengths
        self.serial = serial
        self.where = place
        self.kernel_driver_detached = kernel_driver_detached

    def send_output_report(self, report: bytes) -> None:
        try:
            self.dev.ctrl_transfer(
                hid.REQUEST_TYPE_SET_REPORT,
                hid.SET_REPORT,
                hid.OUTPUT_REPORT << 8,
                INTERFACE,
                bytes(report),
                timeout=hid.CONTROL_TIMEOUT_MS,
            )
        except usb.core.USBError as exc:
            raise attach_error(exc, self.where) from exc

    def read_report(self, size: int, timeout_ms: int) -> bytes | None:
        try:
            return self.dev.read(ENDPOINT_IN, size, timeout=timeout_ms).tobytes()
        except usb.core.USBTimeoutError:
            return None
        except usb.core.USBError as exc:
            raise TransportLost(str(exc), is_unplug(exc)) from exc

    def close(self) -> None:
        dev, self.dev = self.dev, None
        if dev is None:
            return
        if self.kernel_driver_detached:
            try:
                usb.util.release_interface(dev, INTERFACE)
                dev.attach_kernel_driver(INTERFACE)
            except (usb.core.USBError, ValueError, NotImplementedError):
                pass  # gone (unplugged) or a backend without kernel drivers
        release(dev)


class PyUsbTransport(Transport):
    """The 1056 through pyusb. backend: a pyusb backend (None: pyusb's default search)."""

    name = "pyusb"
    scheme = "usb"

    def __init__(self, backend=None):
        self.backend = backend

    def candidates(self) -> list[Candidate]:
        return [
            Candidate(device_version(dev.bcdDevice), None, where(dev), dev)
            for dev in find_candidates(self.backend)
        ]

    def read_serial(self, candidate: Candidate) -> str:
        try:
            return read_serial(candidate.handle)
        except usb.core.USBError as exc:
            if is_permission(exc):
                release(candidate.handle)
                raise DevicePermissionDenied(permission_message(candidate.where)) from exc
            return "?"
        except ValueError:
            return "?"

    def release(self, candidate: Candidate) -> None:
        release(candidate.handle)

    def connect(self, candidate: Candidate) -> PyUsbConnection:
        dev = candidate.handle
        detached = False
        try:
            try:
                if dev.is_kernel_driver_active(INTERFACE):
                    dev.detach_kernel_driver(INTERFACE)
                    detached = True
            except NotImplementedError:  # backends without kernel drivers (Windows, macOS)
                pass
            usb.util.claim_interface(dev, INTERFACE)
            descriptor = dev.ctrl_transfer(
                hid.REQUEST_TYPE_GET_INTERFACE_DESCRIPTOR,
                hid.GET_DESCRIPTOR,
                hid.REPORT_DESCRIPTOR_TYPE << 8,
                INTERFACE,
                255,
                timeout=hid.CONTROL_TIMEOUT_MS,
            )
            lengths = hid.parse_report_lengths(bytes(descriptor))
            serial = read_serial(dev)
        except usb.core.USBError as exc:
            PyUsbConnection(
                dev, hid.ReportLengths(None, None), "", candidate.where, detached
            ).close()
            raise attach_error(exc, candidate.where) from exc
        except Exception:
            PyUsbConnection(
                dev, hid.ReportLengths(None, None), "", candidate.where, detached
            ).close()
            raise
        lengths = hid.ReportLengths(
            lengths.input_bytes or INPUT_REPORT_BYTES,
            lengths.output_bytes or DEFAULT_OUTPUT_REPORT_BYTES,
        )
        return PyUsbConnection(
            dev, lengths, serial, candidate.where, kernel_driver_detached=detached
        )

    def not_found_hint(self) -> str:
        if sys.platform.startswith("linux"):
            return ""
        return "; on Windows and macOS use hid:// (libusb sees the 1056 only with a WinUSB driver installed)"
