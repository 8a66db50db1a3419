"""The Device interface every backend implements, so nothing downstream can tell them apart.

A device delivers :class:`~imuscope.core.samples.SampleBlock` s of raw samples (every sample the hardware
made, at its native interval) from :meth:`Device.read`, plus status events (connected,
disconnected, reconnected, end of stream) from :meth:`Device.poll_events`. It is a context
manager and :meth:`Device.close` is idempotent.
"""

from __future__ import annotations

import threading
from abc import ABC, abstractmethod
from dataclasses import asdict, dataclass, field

from imuscope.core.errors import DeviceError
from imuscope.core.samples import SampleBlock

PHIDGET_1056_NAME = "PhidgetSpatial 3/3/3 1056"


@dataclass
class DeviceInfo:
    """What a device says about itself; written into every log header."""

    url: str
    kind: str  # "usb", "sim" or "replay"
    name: str = PHIDGET_1056_NAME
    serial: str = ""
    firmware: str = ""
    sample_interval_ms: float = 4.0  # native interval between samples
    data_interval_ms: float = 4.0  # event interval the user chose (host-side averaging)
    calibration: dict = field(default_factory=dict)  # the correction in force, JSON-able
    is_live: bool = True  # False for replays: no zeroing, no compass upload

    def header(self) -> dict:
        """Key/value pairs for a log header (CSV v1 ``# key: value``)."""
        return {
            "device": self.name,
            "serial": self.serial,
            "firmware": self.firmware,
            "data_interval_ms": self.data_interval_ms,
            "sample_interval_ms": self.sample_interval_ms,
            "source": self.url,
            "calibration": self.calibration,
        }


@dataclass(frozen=True)
class DeviceCapabilities:
    """What a device can be asked beyond delivering samples, declared by each backend so that
    callers ask instead of probing (the window greys out what a device cannot do)."""

    data_interval: bool = False  # set_data_interval_ms changes how often the device reports
    zero_gyro: bool = False  # zero_gyro(): the next seconds at rest become the gyro offsets
    gyro_offsets: bool = False  # set_gyro_offsets(offsets_dps): offsets subtracted by the device
    compass_correction: bool = False  # set_compass_correction(params): the 13 Phidget numbers
    ground_truth: bool = False  # its blocks carry the true attitude and position (a simulation)


HOST_SIDE_1056 = DeviceCapabilities(
    data_interval=True, zero_gyro=True, gyro_offsets=True, compass_correction=True
)
"""A 1056, and the simulator that behaves as one: its settings are applied host-side by imuscope."""


class UnsupportedOperation(DeviceError, NotImplementedError):
    """A device asked for what its :class:`DeviceCapabilities` do not declare."""


@dataclass
class DeviceEvent:
    """A status change. ``kind`` is one of connected, disconnected, reconnected, end, error, and
    calibration: the host-side corrections changed, announced before the first block carrying
    them (a recorder starts its next file there)."""

    kind: str
    message: str = ""
    time_s: float | None = None  # device time at which it happened, when known


@dataclass
class DeviceCounters:
    """Running totals a device exposes to the status bar and the tests."""

    samples: int = 0
    packets: int = 0
    bad_packets: int = 0
    counter_gaps: int = 0  # jumps in the device's ms counter larger than the packet interval
    lost_samples: int = 0  # samples the counter says were made but never arrived
    compass_dropouts: int = 0  # samples without a compass value
    saturated: int = 0
    timeouts: int = 0
    short_reads: int = 0
    late_packets: int = 0
    reconnects: int = 0
    unauthenticated: int = 0  # datagrams without a valid signature (a udp:// device with a key)

    def as_dict(self) -> dict:
        return asdict(self)


class Device(ABC):
    """Base of every backend. Subclasses implement _open, _read and _close, and declare in
    ``capabilities`` which of the settings below they take."""

    capabilities = DeviceCapabilities()

    def __init__(self, url: str):
        self.url = url
        self.info = DeviceInfo(url=url, kind=url.split(":", 1)[0])
        self.counters = DeviceCounters()
        self._events: list[DeviceEvent] = []
        self._events_lock = threading.Lock()
        self._opened = False
        self._closed = False
        self.exhausted = False  # True once the device will deliver nothing more

    # --- lifecycle -------------------------------------------------------------------------
    def open(self) -> "Device":
        if not self._opened:
            self._open()
            self._opened = True
            self.emit("connected", f"{self.info.name} {self.info.serial}".strip())
        return self

    def close(self) -> None:
        """Release the device. Safe to call twice and from any thread."""
        if self._opened and not self._closed:
            self._closed = True
            self._close()

    @property
    def is_open(self) -> bool:
        return self._opened and not self._closed

    def __enter__(self) -> "Device":
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    # --- data ------------------------------------------------------------------------------
    def read(self, timeout_s: float = 0.1) -> SampleBlock | None:
        """The next block of samples, or None when nothing arrived within timeout_s.

        Never raises for a disconnection: the device emits a 'disconnected' event and sets
        ``exhausted`` (unless it can wait for a replug).
        """
        if not self.is_open:
            raise RuntimeError(f"{self.url}: read() on a device that is not open")
        block = self._read(timeout_s)
        if block is not None and len(block):
            self.counters.samples += len(block)
            return block
        return None

    def emit(self, kind: str, message: str = "", time_s: float | None = None) -> None:
        with self._events_lock:
            self._events.append(DeviceEvent(kind, message, time_s))

    def poll_events(self) -> list[DeviceEvent]:
        """Events since the last call, oldest first."""
        with self._events_lock:
            events, self._events = self._events, []
        return events

    def _publish_calibration(self, calibration: dict, time_s: float | None = None) -> None:
        """Put the corrections now in force into the device info. Settings take effect inside a
        read, so once streaming a change is announced with a "calibration" event that the reader
        dispatches before the block that is the first to carry it."""
        changed = self.info.calibration.get("host") != calibration.get("host")
        self.info.calibration = calibration
        if changed and self._opened:
            self.emit("calibration", "host-side corrections changed", time_s)

    # --- settings (live devices override; replays refuse politely) ------------------------
    def set_data_interval_ms(self, interval_ms: float) -> None:
        self.info.data_interval_ms = float(interval_ms)

    def zero_gyro(self) -> None:
        """Start host-side gyro zeroing (see the USB driver); ``capabilities.zero_gyro``."""
        raise UnsupportedOperation(
            f"{self.url}: {self.info.kind} devices cannot zero the gyroscope"
        )

    def set_gyro_offsets(self, offsets_dps) -> None:
        """Replace the gyro offsets (°/s, 3) the device subtracts; ``capabilities.gyro_offsets``."""
        raise UnsupportedOperation(f"{self.url}: {self.info.kind} devices cannot take gyro offsets")

    def set_compass_correction(self, params: dict | None) -> None:
        """Apply a compass correction (the 13 Phidget numbers as a dict) or None to reset;
        ``capabilities.compass_correction``."""
        raise UnsupportedOperation(
            f"{self.url}: {self.info.kind} devices cannot take a compass correction"
        )

    @property
    def gyro_zero_status(self) -> tuple[str, str]:
        """('idle' | 'zeroing' | 'done' | 'refused', reason): a device that cannot zero is idle."""
        return "idle", ""

    def wait_for_settings(self, timeout_s: float = 1.0) -> bool:
        """Wait until the settings requested so far apply to every block delivered from now on
        (True) or ``timeout_s`` passed (False). A backend without host-side settings has none."""
        return True

    # --- backend hooks ---------------------------------------------------------------------
    @abstractmethod
    def _open(self) -> None: ...

    @abstractmethod
    def _read(self, timeout_s: float) -> SampleBlock | None: ...

    @abstractmethod
    def _close(self) -> None: ...
