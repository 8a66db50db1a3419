"""How the 1056 driver reaches the device: one interface, two transports (pyusb, hidapi).

The driver (:mod:`imuscope.core.devices.usb.driver`) owns everything that is the same on every
transport: choosing the device (model by version, serial), READCALIB and the wait for the
calibration packet, the read loop (time-outs retried, short reads counted, > 30 in a row is a
loss), the decoder, the host corrections, unplug and replug. A transport only moves reports:

- :meth:`Transport.candidates`: what it sees on 06c2:0033 (any model), with the device version;
- :meth:`Transport.read_serial`: a candidate's serial (may open it; a refusal is an error);
- :meth:`Transport.connect`: open it for streaming → a :class:`Connection`, or a
  :class:`~imuscope.core.errors.DeviceError` that names the situation (permission, in use, gone);
- :meth:`Connection.send_output_report` (the report's bytes, no report-ID byte) and
  :meth:`Connection.read_report` (one input report's bytes, ``None`` on a time-out, or
  :class:`TransportLost`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

from imuscope.core.devices.usb.hid import ReportLengths

VENDOR_ID = 0x06C2
PRODUCT_ID = 0x0033


def device_version(bcd_device: int) -> int:
    """The vendor library's device version: bcd < 0x100 → bcd × 100, else high × 100 + low (binary)."""
    bcd_device = int(bcd_device)
    if bcd_device < 0x100:
        return bcd_device * 100
    return (bcd_device >> 8) * 100 + (bcd_device & 0xFF)


@dataclass
class Candidate:
    """A device on 06c2:0033 as a transport enumerates it, before it is opened.

    version: device version (from bcdDevice / hidapi's release_number). serial: known without
    opening (hidapi), else None. where: for messages ("USB 06c2:0033, bus 1 address 4").
    handle: the transport's own object (a pyusb device, a hidapi enumeration dict).
    """

    version: int
    serial: str | None
    where: str
    handle: Any


class TransportLost(Exception):
    """The open device stopped answering. ``unplugged``: it is gone (not merely failing)."""

    def __init__(self, reason: str, unplugged: bool):
        super().__init__(reason)
        self.unplugged = unplugged


class Connection(ABC):
    """An opened 1056 that moves reports. ``report_lengths``: bytes per input / output report."""

    report_lengths: ReportLengths
    serial: str
    where: str

    @abstractmethod
    def send_output_report(self, report: bytes) -> None:
        """Send one output report (its bytes, without a report-ID byte). Only used while attaching:
        raises :class:`~imuscope.core.errors.DeviceError` (subclasses as for :meth:`Transport.connect`)."""

    @abstractmethod
    def read_report(self, size: int, timeout_ms: int) -> bytes | None:
        """One input report of up to ``size`` bytes; None after ``timeout_ms`` without one;
        :class:`TransportLost` when the device went away or failed."""

    @abstractmethod
    def close(self) -> None:
        """Give the device back. Idempotent, never raises (it may already be gone)."""


class Transport(ABC):
    """A way to reach the 1056: ``name`` (pyusb, hidapi) and its URL ``scheme`` (usb, hid)."""

    name: str
    scheme: str

    @abstractmethod
    def candidates(self) -> list[Candidate]:
        """Devices on 06c2:0033, any model. DeviceNotFound when the transport's library is missing."""

    @abstractmethod
    def read_serial(self, candidate: Candidate) -> str:
        """The candidate's serial ("?" when unreadable); DevicePermissionDenied when refused."""

    def release(self, candidate: Candidate) -> None:
        """Free whatever enumerating or reading the serial took (pyusb: resources)."""

    @abstractmethod
    def connect(self, candidate: Candidate) -> Connection:
        """Open the candidate for streaming, or a DeviceError naming why not."""

    def not_found_hint(self) -> str:
        """Said after "no PhidgetSpatial 1056 is attached": what may hide it from this transport."""
        return ""
