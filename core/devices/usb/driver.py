"""The PhidgetSpatial 1056 driver: discovery, attach, streaming, unplug and replug, on any transport.

The same code drives a real 1056 through pyusb (``usb://``, :mod:`pyusb_transport`) or hidapi
(``hid://``, :mod:`hidapi_transport`), and the fakes of both (``fake_backend``, ``fake_hid``):
only the :class:`~imuscope.core.devices.usb.transport.Transport` differs. Sequence (spec
phidget1056-usb.md §1.4, §1.5, §3.1):

1. find 06c2:0033; device version from bcdDevice; refuse versions ≥ 300 (1042/1044) by name;
2. open it (pyusb: detach the kernel HID driver, claim interface 0, report lengths from the
   report descriptor; hidapi: open the system's HID device); READCALIB (0x01) as an output report;
3. read until the 0x80 calibration packet (≤ ~1 s, data packets discarded);
4. stream input reports (500 ms timeouts retried, short reads skipped, > 30 in a row is an
   error) through :class:`StreamDecoder` and the host corrections (gyro zeroing, compass).

An unplug ends the current read with every sample received so far and a ``disconnected``
event; with ``reconnect`` the driver polls for the same serial, attaches it again (the host-side
settings are kept and re-applied) and joins its timeline to the old one.
"""

from __future__ import annotations

import threading
import time

from imuscope.core.devices.base import HOST_SIDE_1056, Device
from imuscope.core.devices.interval import DataIntervalAverager, validate_interval_ms
from imuscope.core.devices.usb import hid
from imuscope.core.devices.usb.calibration_packet import (
    CALIBRATION_PACKET_TYPE,
    is_neg_gain_version,
)
from imuscope.core.devices.host_corrections import HostCorrections
from imuscope.core.devices.usb.packets import INPUT_REPORT_BYTES, StreamDecoder

# the pyusb helpers and device_version stay importable from the driver, where they used to live
from imuscope.core.devices.usb.pyusb_transport import (  # noqa: F401 - the re-exported names
    ENDPOINT_IN,
    INTERFACE,
    PyUsbTransport,
    find_candidates,
    permission_message,
    read_serial,
    release,
)
from imuscope.core.devices.usb.raw_capture import RawCaptureWriter
from imuscope.core.devices.usb.transport import (  # noqa: F401 - device_version re-exported
    PRODUCT_ID,
    VENDOR_ID,
    Candidate,
    Connection,
    Transport,
    TransportLost,
    device_version,
)
from imuscope.core.errors import DeviceError, DeviceNotFound, UnsupportedDevice
from imuscope.core.samples import SampleBlock

READCALIB = 0x01
READ_TIMEOUT_MS = 500
CALIBRATION_WAIT_S = 1.0
CALIBRATION_WAIT_PACKETS = 125
MAX_SHORT_READS_IN_A_ROW = 30
DEFAULT_OUTPUT_REPORT_BYTES = 8
UDEV_RULE = "packaging/70-imuscope-phidget1056.rules"
PERMISSION_HINT = (
    f"install the udev rule {UDEV_RULE}: sudo cp {UDEV_RULE} /etc/udev/rules.d/ && "
    "sudo udevadm control --reload-rules && sudo udevadm trigger, then unplug and replug the 1056 "
    "(see packaging/README-udev.md)"
)


def model_for_version(version: int) -> str:
    """Which PhidgetSpatial sits on product id 0x33 at this device version."""
    if version < 200:
        return "1056"
    if version < 300:
        return "1056 (NEG_GAIN firmware)"
    if version < 400:
        return "1042 (PhidgetSpatial 3/3/3 Basic)"
    if version < 500:
        return "1044 (PhidgetSpatial Precision 3/3/3)"
    if version < 600:
        return "1044_1 (PhidgetSpatial Precision 3/3/3)"
    return f"unknown model (version {version})"


def is_supported_version(version: int) -> bool:
    return version < 300


class Phidget1056Device(Device):
    """A PhidgetSpatial 1056 (``usb://[SERIAL]`` through pyusb, ``hid://[SERIAL]`` through hidapi).

    ``read()`` returns every raw 4 ms sample (what gets recorded), with the device's own
    timestamps, gyro offsets and the compass correction applied. ``read_averaged()`` returns the
    same stream grouped at the data interval (host-side, as the vendor library does).

    transport: how to reach it (a :class:`~imuscope.core.devices.usb.transport.Transport`; None: pyusb
    with ``backend``, a pyusb backend, None for pyusb's default). serial: require this serial
    number. interval_ms: data interval (4, or 8…1000 in steps of 8) for read_averaged / info.
    reconnect: after an unplug, wait for the same device and continue. raw_path: also write a raw
    capture (see raw_capture.py). clock: an object with ``monotonic()`` and ``sleep(s)`` (the
    ``time`` module; a simulated clock runs a fake device's hours in seconds).
    """

    capabilities = HOST_SIDE_1056

    def __init__(
        self,
        url: str,
        *,
        backend=None,
        transport: Transport | None = None,
        serial: str | None = None,
        interval_ms: float = 8,
        reconnect: bool = True,
        raw_path=None,
        replug_poll_s: float = 0.25,
        calibration_wait_s: float = CALIBRATION_WAIT_S,
        clock=time,
    ):
        super().__init__(url)
        self.info.kind = "usb"  # a 1056 on USB whichever transport reaches it
        self.backend = backend
        self.transport = transport if transport is not None else PyUsbTransport(backend)
        self.clock = clock
        self.wanted_serial = serial or None
        self.reconnect = reconnect
        self.raw_path = raw_path
        self.replug_poll_s = replug_poll_s
        self.calibration_wait_s = calibration_wait_s
        self.averager = DataIntervalAverager(interval_ms)
        self.info.data_interval_ms = float(self.averager.interval_ms)
        self.info.sample_interval_ms = 4.0
        self.corrections = HostCorrections(
            on_zero_finished=self._zero_finished, on_setting=self._setting_applied
        )
        self.decoder: StreamDecoder | None = None
        self.version: int | None = None
        self.report_lengths = hid.ReportLengths(INPUT_REPORT_BYTES, DEFAULT_OUTPUT_REPORT_BYTES)
        self.capture: RawCaptureWriter | None = None
        self._connection: Connection | None = None
        self._io_lock = threading.RLock()
        self._short_reads_in_a_row = 0
        self._last_replug_attempt = 0.0
        self._replug_problem_reported = False

    # --- attach ------------------------------------------------------------------------------
    def _select(self) -> Candidate:
        """The device to open, or the right error (not found / unsupported model / permission)."""
        transport = self.transport
        unsupported = []
        others = []
        for candidate in transport.candidates():
            version = candidate.version
            serial = candidate.serial
            if serial is None and (
                self.wanted_serial is not None or not is_supported_version(version)
            ):
                serial = transport.read_serial(
                    candidate
                )  # a refusal here is DevicePermissionDenied
            if self.wanted_serial is not None and serial != self.wanted_serial:
                others.append(serial)
                transport.release(candidate)
                continue
            if not is_supported_version(version):
                unsupported.append((serial, version, candidate.where))
                transport.release(candidate)
                continue
            return candidate
        if unsupported:
            serial, version, where = unsupported[0]
            raise UnsupportedDevice(
                f"the device on {where} (serial {serial}, version {version}) is a "
                f"PhidgetSpatial {model_for_version(version)}, which imuscope does not support yet: it speaks a "
                "different packet format; only the 1056 (device versions below 300) is supported"
            )
        hint = transport.not_found_hint()
        if self.wanted_serial is not None:
            seen = f" (attached: {', '.join(others)})" if others else ""
            raise DeviceNotFound(
                f"no PhidgetSpatial 1056 with serial {self.wanted_serial} is attached "
                f"through {transport.name}{seen}{hint}"
            )
        raise DeviceNotFound(
            f"no PhidgetSpatial 1056 is attached (USB {VENDOR_ID:04x}:{PRODUCT_ID:04x}, "
            f"looked for through {transport.name}){hint}"
        )

    def _attach(self) -> None:
        candidate = self._select()
        connection = self.transport.connect(candidate)  # DeviceError subclasses name the refusal
        try:
            self._configure(connection, candidate.version)
        except BaseException:
            connection.close()
            raise

    def _configure(self, connection: Connection, version: int) -> None:
        self.report_lengths = connection.report_lengths
        serial = connection.serial
        neg_gain = is_neg_gain_version(version)
        if self.decoder is None:
            self.decoder = StreamDecoder(neg_gain=neg_gain)
        self.decoder.neg_gain = neg_gain
        if self.capture is None and self.raw_path is not None:
            self.capture = RawCaptureWriter(
                self.raw_path,
                {
                    "vendor_id": VENDOR_ID,
                    "product_id": PRODUCT_ID,
                    "version": version,
                    "serial": serial,
                    "model": model_for_version(version),
                    "neg_gain": neg_gain,
                    "name": self.info.name,
                    "input_report_bytes": self.report_lengths.input_bytes,
                    "output_report_bytes": self.report_lengths.output_bytes,
                    "source": self.url,
                    "transport": self.transport.name,
                },
            )
        command = bytes([READCALIB]) + bytes(self.report_lengths.output_bytes - 1)
        connection.send_output_report(command)
        if self.capture is not None:
            self.capture.output_report(self.clock.monotonic(), command)
        self._wait_for_calibration(connection, version, serial)
        self._connection = connection
        self.version = version
        self.info.serial = serial
        self.info.firmware = str(version)
        self.info.name = f"PhidgetSpatial 3/3/3 {model_for_version(version)}"
        self._update_calibration_info()

    def _wait_for_calibration(self, connection: Connection, version: int, serial: str) -> None:
        clock = self.clock
        deadline = clock.monotonic() + self.calibration_wait_s
        discarded = 0
        before = self.decoder.calibration_packets
        for _ in range(CALIBRATION_WAIT_PACKETS):
            remaining_ms = int((deadline - clock.monotonic()) * 1000)
            if remaining_ms <= 0:
                break
            try:
                data = connection.read_report(
                    self.report_lengths.input_bytes, max(1, min(READ_TIMEOUT_MS, remaining_ms))
                )
            except TransportLost as exc:
                if exc.unplugged:
                    raise DeviceNotFound(
                        f"the PhidgetSpatial 1056 ({connection.where}) went away while attaching"
                    ) from exc
                raise DeviceError(
                    f"cannot attach the PhidgetSpatial 1056 ({connection.where}): {exc}"
                ) from exc
            if data is None:
                continue
            host = clock.monotonic()
            if data[:1] == bytes([CALIBRATION_PACKET_TYPE]):
                if self.capture is not None:
                    self.capture.packet(host, data)
                self.decoder.feed(data, host)
                if self.decoder.calibration_packets > before:
                    return
            else:
                discarded += 1
                if self.capture is not None:
                    self.capture.packet(host, data, discarded=True)
        raise DeviceError(
            f"PhidgetSpatial {model_for_version(version)} serial {serial}: no calibration packet within "
            f"{self.calibration_wait_s:g} s after READCALIB ({discarded} data packets discarded"
            + (f"; last problem: {self.decoder.last_reject}" if self.decoder.last_reject else "")
            + "); unplug and replug the device"
        )

    def _open(self) -> None:
        self._attach()

    # --- settings (take effect between two reads, in the same place in a raw capture) ------------
    def set_data_interval_ms(self, interval_ms: float) -> None:
        self.averager.interval_ms = validate_interval_ms(interval_ms)
        self.info.data_interval_ms = float(self.averager.interval_ms)

    def zero_gyro(self) -> None:
        """Start host-side zeroing: the next 2 s of rate become the offsets (refused if it moved)."""
        self.corrections.request_zero_gyro()

    def set_gyro_offsets(self, offsets_dps) -> None:
        """Replace the gyro offsets (°/s, 3; subtracted from the readings), e.g. from a profile."""
        self.corrections.request_gyro_offsets(offsets_dps)

    def set_compass_correction(self, params) -> None:
        """The 13 Phidget numbers (dict or sequence, or a Phidget13Correction), None to reset.

        Validated now (CalibrationError with the reason); applied from the next read on.
        """
        self.corrections.request_compass_correction(params)

    def wait_for_settings(self, timeout_s: float = 1.0) -> bool:
        return self.corrections.wait_settled(timeout_s)

    @property
    def gyro_zero_status(self) -> tuple[str, str]:
        """('idle' | 'zeroing' | 'done' | 'refused', reason)."""
        return self.corrections.zero_status()

    def _setting_applied(self, kind: str, value) -> None:
        """A host-side setting took effect: note it in the capture and in the device info."""
        if self.capture is not None:
            host = self.clock.monotonic()
            if kind == "zero_gyro":
                self.capture.event(host, "zero_gyro")
            elif kind == "gyro_offsets":
                self.capture.event(host, "gyro_offsets", offsets_dps=value)
            else:
                self.capture.event(
                    host,
                    "compass_correction",
                    phidget13=None if value.is_identity else value.as_phidget13(),
                )
        self._update_calibration_info()

    def _zero_finished(self, accepted: bool, message: str) -> None:
        self._update_calibration_info()
        if not accepted:
            self.emit("error", message, self.decoder.last_time_s if self.decoder else None)

    def _update_calibration_info(self) -> None:
        calibration = {"host": self.corrections.as_dict()}
        if self.decoder is not None and self.decoder.calibration is not None:
            calibration["factory"] = self.decoder.calibration.as_dict()
        self._publish_calibration(calibration, self.decoder.last_time_s if self.decoder else None)

    # --- streaming ---------------------------------------------------------------------------
    def _read(self, timeout_s: float) -> SampleBlock | None:
        with self._io_lock:
            self.corrections.apply_pending()
            if self._connection is None:
                self._try_replug(timeout_s)
                if self._connection is None:
                    return None
            packets, host_times = self._read_packets(timeout_s)
            block = self.decoder.feed_many(packets, host_times) if packets else None
            for name, value in self.decoder.counters.items():
                setattr(self.counters, name, value)
            if self.capture is not None:
                self.capture.flush()
            return self.corrections.apply(block)

    def _read_packets(self, timeout_s: float):
        """Input reports for up to timeout_s: returns early once ~16 ms of data is in hand."""
        clock = self.clock
        start = clock.monotonic()
        deadline = start + max(0.001, timeout_s)
        packets, host_times = [], []
        size = self.report_lengths.input_bytes
        connection = self._connection
        while True:
            remaining_ms = int((deadline - clock.monotonic()) * 1000)
            if remaining_ms <= 0 and packets:
                break
            try:
                data = connection.read_report(size, max(1, min(READ_TIMEOUT_MS, remaining_ms)))
            except TransportLost as exc:
                self._lost(str(exc), exc.unplugged)
                break
            if data is None:
                self.counters.timeouts += 1
                if clock.monotonic() >= deadline:
                    break
                continue
            host = clock.monotonic()
            if self.capture is not None:
                self.capture.packet(host, data)
            if len(data) < size:
                self.counters.short_reads += 1
                self._short_reads_in_a_row += 1
                if self._short_reads_in_a_row > MAX_SHORT_READS_IN_A_ROW:
                    self._lost(f"{self._short_reads_in_a_row} short reads in a row", False)
                    break
                continue
            self._short_reads_in_a_row = 0
            packets.append(data)
            host_times.append(host)
            if len(packets) >= 64 or (host - start >= 0.016) or host >= deadline:
                break
        return packets, host_times

    def _lost(self, reason: str, unplugged: bool) -> None:
        """The device stopped answering: drop the connection, say so, and wait for it (or stop)."""
        connection, self._connection = self._connection, None
        if connection is not None:
            connection.close()
        last = self.decoder.last_time_s if self.decoder else None
        message = (
            "device disconnected (unplugged)" if unplugged else f"device disconnected: {reason}"
        )
        if self.capture is not None:
            self.capture.event(self.clock.monotonic(), "disconnected", reason=message)
        if self.reconnect:
            message += "; waiting for it to be plugged in again"
        else:
            self.exhausted = True
        self.emit("disconnected", message, last)
        self._last_replug_attempt = self.clock.monotonic()
        self._replug_problem_reported = False

    def _try_replug(self, timeout_s: float) -> None:
        if not self.reconnect:
            self.exhausted = True
            return
        clock = self.clock
        wait_s = self._last_replug_attempt + self.replug_poll_s - clock.monotonic()
        if wait_s > 0:
            clock.sleep(min(wait_s, max(0.0, timeout_s)))
            if self._last_replug_attempt + self.replug_poll_s > clock.monotonic():
                return
        self._last_replug_attempt = clock.monotonic()
        wanted, self.wanted_serial = (
            self.wanted_serial,
            self.wanted_serial or self.info.serial or None,
        )
        try:
            self._attach()
        except (DeviceNotFound, UnsupportedDevice):
            return
        except DeviceError as exc:  # permission, busy, no calibration: say it once, keep trying
            if not self._replug_problem_reported:
                self._replug_problem_reported = True
                self.emit("error", f"replugged device cannot be attached yet: {exc}")
            return
        finally:
            self.wanted_serial = wanted
        self.decoder.mark_reconnect()
        self.counters.reconnects += 1
        if self.capture is not None:
            self.capture.event(clock.monotonic(), "reconnected", serial=self.info.serial)
        self.emit(
            "reconnected",
            f"{self.info.name} {self.info.serial} reattached; data interval, gyro offsets "
            "and compass correction re-applied",
            self.decoder.last_time_s,
        )

    def read_averaged(self, timeout_s: float = 0.1) -> SampleBlock | None:
        """Like read(), grouped at the data interval (None when no event completed)."""
        block = self.read(timeout_s)
        if block is None:
            return None
        events = self.averager.process(block)
        return events if len(events) else None

    def _close(self) -> None:
        with self._io_lock:
            connection, self._connection = self._connection, None
            if connection is not None:
                connection.close()
            if self.capture is not None:
                self.capture.close()
