"""A UDP stream as a device: ``udp://:9870`` receives what ``imuscope stream`` or the window's
Stream over UDP sends, so a 1056 on one machine (a Raspberry Pi by the bench) can be watched,
recorded and processed on another, with the whole pipeline there.

Where it listens: ``udp://:PORT`` (and ``udp://``) listens on the loopback, 127.0.0.1, so only
this machine can send to it; listening to the network is asked for by its address:
``udp://0.0.0.0:9870`` (every interface), ``udp://[::]:9870`` (IPv6) or one interface's address.
The device's name (the status line, the log header) says which.

Every datagram is checked (``imuscope.core.devices.udp_datagrams``: strict JSON, finite numbers, readings
a 1056 can make) and placed in time (``imuscope.core.devices.udp_timeline``: ``seq`` and time moving on by
plausible steps; a jump is taken only once the datagrams after it confirm it). A refused one is
counted in ``bad_packets``, its reason in ``rejects``, and changes nothing for those after it.
Repeats and late ones are ``late_packets``; ``seq`` skipped is ``lost_samples``.

Query parameters: ``interval_ms`` (the stream's sample interval, default 4), ``quiet_s`` (no
datagram for that long, default 2 s, is a "disconnected" event; the next one "reconnected"),
``key_file`` (a shared key, ``imuscope.core.udp.auth``: only datagrams signed with it are taken).
"""

from __future__ import annotations

import ipaddress
import select
import socket
import time
from collections import Counter

import numpy as np

from imuscope.core.devices.base import Device
from imuscope.core.devices.udp_datagrams import (
    NOT_AUTHENTICATED,
    SENSORS,
    Rejected,
    parse_datagram,
)
from imuscope.core.devices.udp_timeline import DatagramTimeline
from imuscope.core.errors import DeviceError
from imuscope.core.samples import SampleBlock
from imuscope.core.udp.auth import KeyFileError, read_key_file
from imuscope.core.udp.stream import DEFAULT_PORT, format_address, parse_address

LOOPBACK = "127.0.0.1"
MAX_DATAGRAMS_PER_READ = 4096
RECEIVE_BUFFER_BYTES = 4 << 20  # the kernel caps it (net.core.rmem_max); ask for room for bursts
MAX_REASONS = 32  # distinct reasons kept; more are counted together
UNCONFIRMED = "a jump in seq or time that the datagrams after it did not confirm"


def bind_address(target: str) -> tuple[str, int]:
    """``""`` → the loopback on DEFAULT_PORT; ``":9871"`` → the loopback; else HOST:PORT as written
    (``0.0.0.0:9870`` listens to the network)."""
    if not target:
        return LOOPBACK, DEFAULT_PORT
    if target.startswith(":"):
        return parse_address(LOOPBACK + target)
    return parse_address(target)


def reach(host: str) -> str:
    """Who can send to a socket bound to ``host``: this machine only, or the network."""
    if host.lower() in ("localhost", "localhost."):
        return "this machine only"
    try:
        address = ipaddress.ip_address(host)
    except ValueError:
        return "the network"
    return "this machine only" if address.is_loopback else "the network"


def open_udp_url(url: str, query: dict, target: str) -> UdpDevice:
    """Factory registered for ``udp://`` (see imuscope.core.devices.registry)."""
    try:
        address = bind_address(target)
        interval_ms = float(query.get("interval_ms", 4.0))
        quiet_s = float(query.get("quiet_s", 2.0))
        if not 0.1 <= interval_ms <= 60_000 or not 0.01 <= quiet_s <= 3600:
            raise ValueError("interval_ms must be 0.1 to 60000 and quiet_s 0.01 to 3600")
        key = read_key_file(query["key_file"]) if query.get("key_file") else None
    except (ValueError, KeyFileError) as exc:
        raise DeviceError(f"{url!r}: {exc}") from None
    return UdpDevice(url, address, interval_ms=interval_ms, quiet_s=quiet_s, key=key)


class UdpDevice(Device):
    def __init__(
        self,
        url: str,
        address: tuple[str, int],
        interval_ms: float = 4.0,
        quiet_s: float = 2.0,
        key=None,
    ):
        """address: (host, port) to bind; key: a imuscope.core.udp.auth.SharedKey, or None to take unsigned datagrams."""
        super().__init__(url)
        self.address = address
        self.quiet_s = float(quiet_s)
        self.key = key
        info = self.info
        info.kind = "udp"
        signed = (
            "signed" if key is not None else "unsigned"
        )  # the key file's path stays out of log headers
        info.name = f"UDP stream on {format_address(address)} (from {reach(address[0])}, {signed})"
        info.serial = f"udp-{address[1]}"
        info.sample_interval_ms = info.data_interval_ms = float(interval_ms)
        info.is_live = False  # a remote device: this side cannot zero it or upload to it
        self.timeline = DatagramTimeline(interval_ms / 1000.0)
        self.rejects: Counter = Counter()  # reason → datagrams refused for it
        self._refused = 0
        self._socket: socket.socket | None = None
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
            raise DeviceError(
                f"{self.url}: cannot listen on {host}:{port}: {exc.strerror or exc}"
            ) from None
        sock.setblocking(False)
        self._socket = sock
        self._last_datagram = time.monotonic()

    def _close(self) -> None:
        self.timeline.finish()
        self._update_counters()
        if self._socket is not None:
            self._socket.close()

    def _read(self, timeout_s: float) -> SampleBlock | None:
        ready, _, _ = select.select([self._socket], [], [], max(timeout_s, 0.0))
        if not ready:
            if not self._silent and time.monotonic() - self._last_datagram > self.quiet_s:
                self._silent = True
                self.emit(
                    "disconnected",
                    f"no datagram on {format_address(self.address)} for {self.quiet_s:g} s",
                )
            return None
        rows = []
        for _ in range(MAX_DATAGRAMS_PER_READ):
            try:
                data = self._socket.recv(65536)
            except BlockingIOError:
                break
            except OSError:  # e.g. ICMP errors surfacing on the socket: not a datagram
                continue
            self.counters.packets += 1
            rows.extend(self._place(data))
        self._last_datagram = time.monotonic()
        if self._silent:
            self._silent = False
            self.emit("reconnected", "datagrams again")
        self._update_counters()
        for note in self.timeline.notes:
            self.emit("reconnected", note)
        self.timeline.notes.clear()
        return self._block(rows) if rows else None

    def _place(self, data: bytes) -> list:
        """The datagrams taken now: (timeline s, Datagram) each; a refused one is counted."""
        try:
            datagram = parse_datagram(data, None if self.key is None else self.key.key)
        except Rejected as refused:
            self._refuse(refused.reason)
            return []
        return self.timeline.place(datagram, time.monotonic())

    def _refuse(self, reason: str) -> None:
        self._refused += 1
        if reason == NOT_AUTHENTICATED:
            self.counters.unauthenticated += 1
        key = (
            reason
            if reason in self.rejects or len(self.rejects) < MAX_REASONS
            else "other problems"
        )
        self.rejects[key] += 1

    def _update_counters(self) -> None:
        timeline = self.timeline
        if timeline.unconfirmed:
            self.rejects[UNCONFIRMED] = timeline.unconfirmed
        counters = self.counters
        counters.bad_packets = self._refused + timeline.unconfirmed
        counters.late_packets = timeline.late
        counters.lost_samples = timeline.lost_samples
        counters.counter_gaps = timeline.gaps
        counters.reconnects = timeline.restarts

    def dropped_summary(self) -> str | None:
        """One line on what was refused, for a command's summary; None when nothing was."""
        self._update_counters()
        parts = [f"{n} {reason}" for reason, n in self.rejects.most_common()]
        if self.counters.late_packets:
            parts.append(f"{self.counters.late_packets} late or repeated")
        if not parts:
            return None
        return f"{self.counters.packets} datagrams, dropped: " + ", ".join(parts)

    def _block(self, rows) -> SampleBlock:
        """rows: (timeline s, Datagram) each."""
        n = len(rows)
        values = {}
        for sensor in SENSORS:
            array = np.full((n, 3), np.nan)
            for i, (_, datagram) in enumerate(rows):
                reading = getattr(datagram, sensor)
                if reading is not None:
                    array[i] = reading
            values[sensor] = array
        valid = np.all(np.isfinite(values["mag_gauss"]), axis=1)
        self.counters.compass_dropouts += int(n - np.count_nonzero(valid))
        return SampleBlock(time_s=np.array([row[0] for row in rows]), **values)
