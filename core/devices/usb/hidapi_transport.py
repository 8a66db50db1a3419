"""The ``hid://`` transport: the 1056 through hidapi (PyPI ``hidapi``, cython-hidapi), beside pyusb.

On Windows and macOS the system's HID driver owns the 1056 and libusb cannot take it without
replacing that driver (which breaks the vendor's software); hidapi talks to the system's driver
instead. On Linux it goes through hidraw (cython-hidapi's ``hidraw`` module; its ``hid`` module
there is hidapi's libusb backend, used only when ``hidraw`` is missing), so the kernel's usbhid
stays bound and the udev rule must cover the ``/dev/hidraw*`` node.

Only cython-hidapi's documented calls: ``enumerate(vid, pid)`` (its dicts give the path, serial
and ``release_number`` = bcdDevice, so a 1044 is refused by name before anything is opened),
``device()``, ``open_path``, ``read(n, timeout_ms)`` (a list of ints; empty on a time-out; an
``IOError`` when the device fails), ``write`` (first byte the report ID: 0, the 1056 has none),
``get_serial_number_string``, ``close``. Input reports come without a report-ID byte (61 bytes).
hidapi gives no report descriptor through those calls, so the lengths are the 1056's: 61 in,
8 out (what phidget21 sends, spec §1.5); should the system refuse 8 bytes, the command byte alone
is sent (hidapi pads it to the device's output length on Windows).

hidapi reports every failure to open as ``IOError("open failed")``. The cause is worked out:
gone (no longer enumerated), refused (Linux: the hidraw node is not readable and writable by us),
otherwise held by another program (Windows/macOS: the Phidget library opens it exclusively).
"""

from __future__ import annotations

import importlib
import os
import sys

from imuscope.core.devices.usb.hid import ReportLengths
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

HID_MODULE_ENV = "IMUSCOPE_HID_MODULE"
INPUT_REPORT_BYTES = 61
OUTPUT_REPORT_BYTES = 8
REPORT_ID = 0x00  # the 1056 uses no numbered reports


def _load_spec(spec: str):
    module_name, _, attribute = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
        return getattr(module, attribute)() if attribute else module
    except (ImportError, AttributeError) as exc:
        raise DeviceError(f"hid module {spec!r} cannot be loaded: {exc}") from exc


def load_hid_module():
    """The hidapi module: $IMUSCOPE_HID_MODULE (module or module:factory; only the environment
    names one, never a URL), else cython-hidapi's ``hidraw`` on Linux, else its ``hid``.
    DeviceNotFound when hidapi is missing."""
    spec = os.environ.get(HID_MODULE_ENV) or None
    if spec:
        return _load_spec(spec)
    names = ("hidraw", "hid") if sys.platform.startswith("linux") else ("hid",)
    for name in names:
        try:
            module = importlib.import_module(name)
        except ImportError:
            continue
        if hasattr(module, "enumerate") and hasattr(module, "device"):
            return module
        # another package also called "hid" (a ctypes wrapper with hid.Device): not cython-hidapi
    raise DeviceNotFound(
        "hidapi is not installed (pip install hidapi): hid:// needs cython-hidapi's hid module"
    )


def _hidraw_node_access(path: bytes | str) -> bool | None:
    """True/False: may we read and write this /dev node; None: not a node we can judge."""
    text = os.fsdecode(path)
    if (
        not sys.platform.startswith("linux")
        or not text.startswith("/dev/")
        or not os.path.exists(text)
    ):
        return None
    return os.access(text, os.R_OK | os.W_OK)


def hidraw_permission_hint() -> str:
    from imuscope.core.devices.usb.driver import PERMISSION_HINT, UDEV_RULE

    return f"the udev rule {UDEV_RULE} also covers the 1056's /dev/hidraw* node: {PERMISSION_HINT}"


def _as_text(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    return str(value)


class HidapiConnection(Connection):
    def __init__(self, transport: HidapiTransport, dev, path, serial: str, place: str):
        self.transport = transport
        self.dev = dev
        self.path = path
        self.serial = serial
        self.where = place
        self.report_lengths = ReportLengths(INPUT_REPORT_BYTES, OUTPUT_REPORT_BYTES)

    def _write(self, report: bytes) -> bool:
        try:
            return self.dev.write(bytes([REPORT_ID]) + bytes(report)) >= 0
        except (OSError, ValueError):
            return False

    def send_output_report(self, report: bytes) -> None:
        report = bytes(report)
        if self._write(report) or self._write(report.rstrip(b"\x00")[:1] or report[:1]):
            return
        if not self.transport.still_enumerated(self.path):
            raise DeviceNotFound(
                f"the PhidgetSpatial 1056 ({self.where}) went away while attaching"
            )
        raise DeviceError(
            f"the PhidgetSpatial 1056 ({self.where}) refused the output report "
            f"{report.hex()} through hidapi; unplug and replug it"
        )

    def read_report(self, size: int, timeout_ms: int) -> bytes | None:
        try:
            data = self.dev.read(size, timeout_ms or 1)  # 0 would block for ever
        except (OSError, ValueError) as exc:
            gone = not self.transport.still_enumerated(self.path)
            raise TransportLost(
                "unplugged" if gone else f"hidapi read failed: {exc}", gone
            ) from exc
        return bytes(data) if data else None

    def close(self) -> None:
        dev, self.dev = self.dev, None
        if dev is not None:
            try:
                dev.close()
            except Exception:
                pass


class HidapiTransport(Transport):
    """The 1056 through hidapi. module: the hid module (None: :func:`load_hid_module`).

    node_access(path) → True / False / None judges a refused open (default: the hidraw node's
    permissions on Linux); tests of the permission message pass their own.
    """

    name = "hidapi"
    scheme = "hid"

    def __init__(self, module=None, node_access=None):
        self.hid = module if module is not None else load_hid_module()
        self.node_access = node_access or _hidraw_node_access

    def _enumerate(self) -> list[dict]:
        try:
            found = self.hid.enumerate(VENDOR_ID, PRODUCT_ID)
        except (OSError, ValueError) as exc:
            raise DeviceError(f"HID enumeration failed: {exc}") from exc
        unique, seen = [], set()
        for info in found:
            if info.get("vendor_id") != VENDOR_ID or info.get("product_id") != PRODUCT_ID:
                continue
            if info.get("path") in seen:
                continue
            seen.add(info.get("path"))
            unique.append(info)
        return unique

    def still_enumerated(self, path) -> bool:
        try:
            return any(info.get("path") == path for info in self._enumerate())
        except DeviceError:
            return False

    def candidates(self) -> list[Candidate]:
        return [
            Candidate(
                device_version(info.get("release_number") or 0),
                _as_text(info.get("serial_number")).strip() or None,
                f"HID {VENDOR_ID:04x}:{PRODUCT_ID:04x}, path {_as_text(info.get('path'))}",
                info,
            )
            for info in self._enumerate()
        ]

    def _open(self, candidate: Candidate):
        dev = self.hid.device()
        try:
            dev.open_path(candidate.handle["path"])
        except (OSError, ValueError) as exc:
            raise self._refusal(candidate, exc) from exc
        return dev

    def _refusal(self, candidate: Candidate, exc: BaseException) -> DeviceError:
        path = candidate.handle["path"]
        if not self.still_enumerated(path):
            return DeviceNotFound(
                f"the PhidgetSpatial 1056 ({candidate.where}) went away while attaching"
            )
        if self.node_access(path) is False:
            return DevicePermissionDenied(
                f"permission denied opening the PhidgetSpatial 1056 ({candidate.where}); {hidraw_permission_hint()}"
            )
        message = in_use_message_hid(candidate.where, exc)
        return DeviceInUse(message)

    def read_serial(self, candidate: Candidate) -> str:
        if candidate.serial:
            return candidate.serial
        try:
            dev = self._open(candidate)
        except DevicePermissionDenied:
            raise
        except DeviceError:
            return "?"
        try:
            return _as_text(dev.get_serial_number_string()).strip() or "?"
        except (OSError, ValueError):
            return "?"
        finally:
            dev.close()

    def connect(self, candidate: Candidate) -> HidapiConnection:
        dev = self._open(candidate)
        serial = candidate.serial
        if not serial:
            try:
                serial = _as_text(dev.get_serial_number_string()).strip()
            except (OSError, ValueError):
                serial = ""
        return HidapiConnection(self, dev, candidate.handle["path"], serial or "?", candidate.where)

    def not_found_hint(self) -> str:
        if sys.platform.startswith("linux"):
            return (
                "; through hidraw the 1056 is missing while a program using usb:// has detached the kernel's "
                "HID driver from it (close that program)"
            )
        return ""


def in_use_message_hid(place: str, exc: BaseException) -> str:
    from imuscope.core.devices.usb.pyusb_transport import in_use_message

    text = in_use_message(place, f"hidapi ({exc})")
    if sys.platform.startswith("linux"):
        text += "; if nothing else uses it, check the udev rule for /dev/hidraw* (packaging/README-udev.md)"
    return text
