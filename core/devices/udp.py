"""A UDP stream as a device: ``udp://:9870`` (or ``udp://HOST:PORT``) receives what ``imuscope
stream`` or the window's Stream over UDP sends, so a 1056 on one machine (a Raspberry Pi by the
bench) can be watched, recorded and processed on another, with the whole pipeline there.

Each datagram is one JSON object in ``core.udp_stream``'s layout; only the readings are taken
(``timestamp``, ``acc_g``, ``gyro_dps``, ``mag_gauss``; a missing sensor is a sample without
that reading), and the receiving side runs its own fusion. Any other program can feed it the
same fields. The readings arrive as the sending side's device delivered them, its host-side
corrections included; the stream's own profile is ``udp-PORT``'s.

- ``seq`` numbers, when present, count lost datagrams (``lost_samples``) and drop repeated or
  late ones (``late_packets``); a datagram that is not such an object is a ``bad_packet``.
- A sender that starts again (``seq`` back to 0, or time going back) continues the timeline
  after the last sample, as a replugged 1056 does, with a "reconnected" event.
- No datagram for ``quiet_s`` (default 2 s): a "disconnected" event; the device waits, and the
  next datagram is "reconnected".

Query parameters: ``interval_ms`` (the stream's sample interval, default 4), ``quiet_s``.
"""

from __future__ import annotations

import math
import select
import socket
import time

import numpy as np

from core.devices.base import Device
from core.errors import DeviceError, LogFormatError
from core.jsonio import loads_strict
from core.samples import SampleBlock
from core.udp_stream import DEFAULT_PORT, parse_address

MAX_DATAGRAMS_PER_READ = 4096
RESTART_BACK_S = 1.0
RECEIVE_BUFFER_BYTES = 4 << 20  # the kernel caps it (net.core.rmem_max); ask for room for bursts
SENSOR_FIELDS = (("acc_g", "acc"), ("gyro_dps", "gyro"), ("mag_gauss", "mag"))


def bind_address(target: str) -> tuple[str, int]:
    """``""`` → all interfaces on DEFAULT_PORT; ``":9871"`` → all interfaces; else HOST:PORT."""
    if not target:
        return "0.0.0.0", DEFAULT_PORT
    if target.startswith(":"):
        return parse_address("0.0.0.0" + target)
    return parse_address(target)


def open_udp_url(url: str, query: dict, target: str) -> "UdpDevice":
    """Factory registered for ``udp://`` (see core.devices.registry)."""
    try:
        address = bind_address(target)
        interval_ms = float(query.get("interval_ms", 4.0))
        quiet_s = float(query.get("quiet_s", 2.0))
    except ValueError as exc:
        raise DeviceError(f"{url!r}: {exc}") from None
    return UdpDevice(url, address, interval_ms=interval_ms, quiet_s=quiet_s)


def _vector(message: dict, key: str):
    """(x, y, z) of ``message[key]``, or None when absent; ValueError when malformed."""
    value = message.get(key)
    if value is None:
        return None
    if not isinstance(value, dict):
        raise ValueError(f"{key} is not an object")
    xyz = tuple(float(value[axis]) for axis in "xyz")
    if not all(math.isfinite(v) for v in xyz):
        raise ValueError(f"{key} holds a number that is not finite")
    return xyz


class UdpDevice(Device):
    def __init__(self, url: str, address: tuple[str, int], interval_ms: float = 4.0, quiet_s: float = 2.0):
        super().__init__(url)
        self.address = address
        self.quiet_s = float(quiet_s)
        info = self.info
        info.kind = "udp"
        info.name = f"UDP stream on port {address[1]}"
        info.serial = f"udp-{address[1]}"
        info.sample_interval_ms = info.data_interval_ms = float(interval_ms)
        info.is_live = False  # a remote device: this side cannot zero it or upload to it
        self._socket: socket.socket | None = None
        self._last_seq: int | None = None
        self._last_time_s: float | None = None
        self._time_shift_s = 0.0  # added to a restarted sender's times, so the timeline goes on
        self._last_datagram = time.monotonic()
        self._silent = False

    def _open(self) -> None:
        host, port = self.address
        try:
            family = socket.getaddrinfo(host, port, type=socket.SOCK_DGRAM)[0][0]
            sock = socket.socket(family, socket.SOCK_DGRAM)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
            sock.bind((host, port))
        except OSError as exc:
            raise DeviceError(f"{self.url}: cannot listen on {host}:{port}: {exc.strerror or exc}") from None
        sock.setblocking(False)
        self._socket = sock
        self._last_datagram = time.monotonic()

    def _close(self) -> None:
        if self._socket is not None:
            self._socket.close()

    def _read(self, timeout_s: float) -> SampleBlock | None:
        ready, _, _ = select.select([self._socket], [], [], max(timeout_s, 0.0))
        if not ready:
            if not self._silent and time.monotonic() - self._last_datagram > self.quiet_s:
                self._silent = True
                self.emit("disconnected", f"no datagram on port {self.address[1]} for {self.quiet_s:g} s")
            return None
        rows = []
        for _ in range(MAX_DATAGRAMS_PER_READ):
            try:
                data = self._socket.recv(65536)
            except BlockingIOError:
                break
            self.counters.packets += 1
            row = self._parse(data)
            if row is not None:
                rows.append(row)
        self._last_datagram = time.monotonic()
        if self._silent:
            self._silent = False
            self.emit("reconnected", "datagrams again")
        return self._block(rows) if rows else None

    def _parse(self, data: bytes):
        """(time s, acc, gyro, mag) of one datagram, None when it is dropped (and counted)."""
        try:
            message = loads_strict(data.decode("utf-8"), self.url)  # no NaN, no repeated keys
            if not isinstance(message, dict):
                raise ValueError("not a JSON object")
            stamp = float(message["timestamp"])
            if not math.isfinite(stamp):
                raise ValueError("the timestamp is not finite")
            readings = [_vector(message, key) for key, _ in SENSOR_FIELDS]
            seq = message.get("seq")
            seq = None if seq is None else int(seq)
        except (LogFormatError, ValueError, KeyError, TypeError, UnicodeDecodeError):
            self.counters.bad_packets += 1
            return None
        # a restart: seq back to 0, or (without seq) time more than RESTART_BACK_S back; a datagram
        # a little late is only late
        went_back_s = 0.0 if self._last_time_s is None else self._last_time_s - (stamp + self._time_shift_s)
        restarted = (seq == 0 and self._last_seq is not None) or (seq is None and went_back_s > RESTART_BACK_S)
        if seq is not None and self._last_seq is not None and not restarted:
            if seq <= self._last_seq:
                self.counters.late_packets += 1
                return None
            self.counters.lost_samples += seq - self._last_seq - 1
        if restarted:
            self._time_shift_s = self._last_time_s + self.info.sample_interval_ms / 1000.0 - stamp
            self.counters.reconnects += 1
            self.emit("reconnected", "the sender started again: its samples continue the timeline")
        self._last_seq = seq if seq is not None else self._last_seq
        time_s = stamp + self._time_shift_s
        if self._last_time_s is not None and time_s <= self._last_time_s:
            self.counters.late_packets += 1
            return None
        self._last_time_s = time_s
        return time_s, *readings

    def _block(self, rows) -> SampleBlock:
        n = len(rows)
        values = {}
        for index, (key, _) in enumerate(SENSOR_FIELDS, start=1):
            array = np.full((n, 3), np.nan)
            for i, row in enumerate(rows):
                if row[index] is not None:
                    array[i] = row[index]
            values[key] = array
        valid = np.all(np.isfinite(values["mag_gauss"]), axis=1)
        self.counters.compass_dropouts += int(n - np.count_nonzero(valid))
        return SampleBlock(time_s=np.array([row[0] for row in rows]), **values)
