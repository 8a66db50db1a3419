"""A fake PhidgetSpatial 1056 behind any transport: the packets it makes and the faults it has.

:class:`FakeUsbDevice` answers SET_REPORT (READCALIB → the 0x80 calibration packet after a few
data packets) and makes interrupt IN packets encoded from samples drawn from any
``next_samples(n) -> SampleBlock`` callable, through the device's factory calibration and
quantisation (the exact inverse of the decoder). Only the values of the samples are used;
timestamps come from the fake's own 16-bit ms counter, as on the real device.

Fault switches (see :class:`FakeFaults` and :meth:`FakeUsbDevice.schedule`): timeouts, short
reads, garbage packets, dropped packets (a counter gap), a calibration packet that never comes,
permission denied on open (errno 13), another program holding it (busy, errno 16), unplug
(errno 19) and replug (the counter restarts at 0),
stalls followed by a burst of late packets, any device version (1042/1044, NEG_GAIN 1056).

The transports' fakes serve it: the pyusb backend (``fake_backend``) and the hidapi module
(``fake_hid``), so the reports are made here, whichever transport reads them. ``clock`` paces it
(``realtime``): the ``time`` module, or a :class:`SimulatedClock` that makes a 30-minute run take
seconds.
"""

from __future__ import annotations

import errno
import itertools
import threading
import time
from collections import deque
from dataclasses import dataclass

import numpy as np
import usb.core

from imuscope.core.devices.usb import hid
from imuscope.core.devices.usb.calibration_packet import (
    DeviceCalibration,
    encode_calibration_packet,
    is_neg_gain_version,
    typical_calibration,
)
from imuscope.core.devices.usb.packets import (
    INPUT_REPORT_BYTES,
    PACKET_INTERVAL_MS,
    SAMPLE_INTERVAL_MS,
    Converter,
    build_data_packet,
)
from imuscope.core.samples import SampleBlock

VENDOR_ID = 0x06C2
PRODUCT_ID = 0x0033

# libusb error codes, with the errno pyusb's libusb1 backend attaches to them
_LIBUSB_NO_DEVICE, _LIBUSB_TIMEOUT = -4, -7


def no_device_error() -> usb.core.USBError:
    """The error pyusb raises for an unplugged device (errno 19)."""
    return usb.core.USBError(
        "No such device (it may have been disconnected)", _LIBUSB_NO_DEVICE, errno.ENODEV
    )


def timeout_error() -> usb.core.USBTimeoutError:
    """The error pyusb raises when a transfer times out."""
    return usb.core.USBTimeoutError("Operation timed out", _LIBUSB_TIMEOUT, errno.ETIMEDOUT)


class SimulatedClock:
    """``monotonic()`` and ``sleep(s)`` on simulated time: sleeping advances it at once.

    Give the same clock to the fake device (``realtime=True``) and to the driver: the device's
    8 ms pacing, the driver's read deadlines and its host timestamps then all run on it.
    """

    def __init__(self, start_s: float = 1000.0):
        self._now = float(start_s)
        self._lock = threading.Lock()

    def monotonic(self) -> float:
        with self._lock:
            return self._now

    def sleep(self, seconds: float) -> None:
        with self._lock:
            self._now += max(0.0, float(seconds))


def version_to_bcd(version: int) -> int:
    """bcdDevice for a device version (inverse of the driver's rule: high byte × 100 + low byte)."""
    return ((int(version) // 100) << 8) | (int(version) % 100)


def still_source(acc_g=(0.0, 0.0, 1.0), gyro_dps=(0.0, 0.0, 0.0), mag_gauss=(0.0, 0.2, -0.45)):
    """``next_samples(n)`` for a device lying still, face up (constant readings, no noise)."""

    def next_samples(n: int) -> SampleBlock:
        return SampleBlock(
            time_s=np.arange(n) * SAMPLE_INTERVAL_MS / 1000.0,
            acc_g=np.tile(acc_g, (n, 1)),
            gyro_dps=np.tile(gyro_dps, (n, 1)),
            mag_gauss=np.tile(mag_gauss, (n, 1)),
        )

    return next_samples


def block_source(block: SampleBlock):
    """``next_samples(n)`` serving ``block`` sample by sample, then nothing (an exhausted source)."""
    position = [0]

    def next_samples(n: int) -> SampleBlock:
        start = position[0]
        position[0] = min(len(block), start + n)
        return block.take(slice(start, position[0]))

    return next_samples


@dataclass
class FakeFaults:
    """Random fault rates (per interrupt read, seeded) and persistent switches."""

    timeout_rate: float = 0.0
    short_read_rate: float = 0.0
    garbage_rate: float = 0.0
    drop_rate: float = 0.0  # a packet the device made but the host never got (counter gap)
    no_calibration: bool = False  # READCALIB is never answered
    permission_denied: bool = False  # open fails with errno 13 (no udev rule)
    held_by_other: bool = (
        False  # another program holds it: claim busy (pyusb), open failed (hidapi)
    )
    calibration_delay_packets: int = 3  # data packets sent between READCALIB and the 0x80 packet


class FakeUsbDevice:
    """One fake 1056 (or, with another ``version``, a 1042/1044 on the same product id)."""

    _addresses = itertools.count(2)

    def __init__(
        self,
        next_samples=None,
        *,
        serial: str = "301234",
        version: int = 100,
        calibration: DeviceCalibration | None = None,
        samples_per_packet=2,
        counter_start_ms: int = 0,
        realtime: bool = False,
        faults: FakeFaults | None = None,
        seed: int = 0,
        output_report_bytes: int = 8,
        keep_served: bool = True,
        product: str = "PhidgetSpatial",
        label: str = "",
        clock=time,
    ):
        self.next_samples = next_samples or still_source()
        self.serial = str(serial)
        self.version = int(version)
        self.neg_gain = is_neg_gain_version(self.version)
        self.calibration = calibration or typical_calibration(seed, self.neg_gain)
        self.calibration_packet = encode_calibration_packet(self.calibration, self.neg_gain)
        self.converter = Converter(self.calibration)
        self._schedule_pattern = (
            list(samples_per_packet)
            if isinstance(samples_per_packet, (list, tuple))
            else [int(samples_per_packet)]
        )
        self.counter_start_ms = int(counter_start_ms)
        self.realtime = realtime
        self.clock = clock
        self.faults = faults or FakeFaults()
        self.rng = np.random.default_rng(seed)
        self.output_report_bytes = output_report_bytes
        self.report_descriptor = hid.report_descriptor(INPUT_REPORT_BYTES, output_report_bytes)
        self.product = product
        self.label = label
        self.keep_served = keep_served
        self.lock = threading.RLock()
        self.plugged = True
        self.generation = 0
        self.address = next(self._addresses)
        self.kernel_driver_bound = True  # usbhid binds the 1056 on Linux until it is detached
        self.out_reports: list[bytes] = []
        # (counter at packet, samples, delivered intact after this connection's calibration packet)
        self.served: list[tuple[int, SampleBlock, bool]] = []
        self.packets_sent = 0
        self.reports_delivered = (
            0  # data reports that reached the host intact after the calibration packet
        )
        self.samples_delivered = 0  # the samples in them (counted even with keep_served=False)
        self.source_exhausted = False
        self._pending: deque = deque()
        self._reset_stream()

    # --- plug state --------------------------------------------------------------------------
    def _reset_stream(self) -> None:
        self._last_sample_ms = self.counter_start_ms  # the device clock: time of its last sample
        self._calibration_countdown: int | None = None
        self._calibration_sent = (
            False  # the host discards data packets until it has the calibration
        )
        self._claimed = False
        self._schedule = itertools.cycle(self._schedule_pattern)
        self._packet_index = 0
        self._stream_start = self.clock.monotonic()
        self._stall_until = 0.0

    def unplug(self) -> None:
        """Pull the cable: every open handle now fails with errno 19 and enumeration misses it."""
        with self.lock:
            self.plugged = False

    def replug(self, counter_start_ms: int = 0) -> None:
        """Plug it back in: a new address, the kernel driver bound again, the ms counter from 0."""
        with self.lock:
            self.counter_start_ms = int(counter_start_ms)
            self.generation += 1
            self.address = next(self._addresses)
            self.kernel_driver_bound = True
            self.plugged = True
            self._reset_stream()

    def schedule(self, kind: str, count: int = 1, seconds: float = 0.0) -> None:
        """Queue one-shot faults for the next interrupt reads, in order.

        kind: 'timeout', 'short' (a truncated packet), 'garbage', 'drop' (a packet lost on the
        way: a counter gap), 'unplug' (at that read), 'stall' (no packets for ``seconds`` while
        the device keeps sampling, then the backlog arrives as a burst of late packets).
        """
        with self.lock:
            for _ in range(count):
                self._pending.append((kind, seconds))

    # --- what it sends -----------------------------------------------------------------------
    def delivered_samples(self) -> SampleBlock:
        """Every sample that reached the host intact after its calibration packet, in order: what the
        driver should return."""
        return SampleBlock.concat([block for _, block, delivered in self.served if delivered])

    def _next_data_packet(self) -> tuple[bytes, int, SampleBlock]:
        n = next(self._schedule)
        block = self.next_samples(n) if n else SampleBlock.empty()
        if len(block) < n:
            self.source_exhausted = True
        n = len(block)
        raw = self.converter.to_counts(block.acc_g, block.gyro_dps, block.mag_gauss)
        compass_valid = np.all(np.isfinite(block.mag_gauss), axis=1)
        counter = self._last_sample_ms & 0xFFFF
        self._last_sample_ms += SAMPLE_INTERVAL_MS * n
        self._packet_index += 1
        return build_data_packet(counter, raw, compass_valid), counter, block

    def _record(self, counter: int, block: SampleBlock, delivered: bool) -> None:
        if delivered:
            self.reports_delivered += 1
            self.samples_delivered += len(block)
        if self.keep_served and len(block):
            self.served.append((counter, block, delivered))

    def produce(self, size: int, timeout_ms: int) -> bytes:
        """The bytes of the next interrupt IN transfer (raises the USB errors the faults call for)."""
        with self.lock:
            if not self.plugged:
                raise no_device_error()
            fault = self._pending.popleft() if self._pending else None
        if fault is not None:
            kind, seconds = fault
            if kind == "unplug":
                self.unplug()
                raise no_device_error()
            if kind == "timeout":
                self.clock.sleep(min(timeout_ms, 5) / 1000.0)
                raise timeout_error()
            if kind == "stall":
                # The device keeps sampling while the host hears nothing; afterwards the backlog
                # arrives back to back (in realtime mode because its due times have passed).
                self._stall_until = self.clock.monotonic() + seconds
        now = self.clock.monotonic()
        if now < self._stall_until:
            wait_s = self._stall_until - now
            if wait_s * 1000.0 > timeout_ms:
                self.clock.sleep(timeout_ms / 1000.0)
                raise timeout_error()
            self.clock.sleep(wait_s)
        if self.realtime:
            due = self._stream_start + self._packet_index * PACKET_INTERVAL_MS / 1000.0
            wait_s = due - self.clock.monotonic()
            if wait_s * 1000.0 > timeout_ms:
                self.clock.sleep(timeout_ms / 1000.0)
                raise timeout_error()
            if wait_s > 0:
                self.clock.sleep(wait_s)
        with self.lock:
            if not self.plugged:
                raise no_device_error()
            if self._calibration_countdown is not None and self._calibration_countdown <= 0:
                self._calibration_countdown = None
                self._calibration_sent = True
                return self.calibration_packet[:size]
            if self.source_exhausted:
                self.clock.sleep(min(timeout_ms, 10) / 1000.0)
                raise timeout_error()
            rate = self.faults
            draw = self.rng.random()
            if fault is None and draw < rate.timeout_rate:
                self.clock.sleep(min(timeout_ms, 2) / 1000.0)
                raise timeout_error()
            if (
                fault is not None
                and fault[0] == "garbage"
                or fault is None
                and self.rng.random() < rate.garbage_rate
            ):
                garbage = bytearray(self.rng.integers(0, 256, size, dtype=np.uint8).tobytes())
                garbage[0] = int(self.rng.choice([t for t in range(256) if t not in (0x00, 0x80)]))
                return bytes(garbage)
            packet, counter, block = self._next_data_packet()
            if self._calibration_countdown is not None:
                self._calibration_countdown -= 1
            self.packets_sent += 1
            if (
                fault is not None
                and fault[0] == "drop"
                or fault is None
                and self.rng.random() < rate.drop_rate
            ):
                self._record(counter, block, False)
                raise DroppedPacket()
            if (
                fault is not None
                and fault[0] == "short"
                or fault is None
                and self.rng.random() < rate.short_read_rate
            ):
                self._record(counter, block, False)
                return packet[: int(self.rng.integers(1, 4 + 18 * max(1, len(block))))]
            self._record(counter, block, self._calibration_sent)
            return packet[:size]

    def set_report(self, data: bytes) -> None:
        with self.lock:
            if not self.plugged:
                raise no_device_error()
            self.out_reports.append(bytes(data))
            if data and data[0] == 0x01 and not self.faults.no_calibration:  # READCALIB
                self._calibration_countdown = self.faults.calibration_delay_packets


class DroppedPacket(Exception):
    """The packet was lost on the wire (raised by :meth:`FakeUsbDevice.produce`): the fake
    transports read the next one instead."""
