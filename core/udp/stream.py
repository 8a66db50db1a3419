"""Live output over UDP: one JSON message per sample, for PlotJuggler, a game engine or a script.

    streamer = UdpStreamer(parse_address("127.0.0.1:9870"))
    streamer.send(block, results)      # the samples and the pipeline's results for them, row by row

Each datagram is one JSON object (no arrays, so PlotJuggler's UDP server with its JSON parser
plots every number as its own series, named by its path, e.g. ``/quat/w``):

    {"seq": 41, "timestamp": 0.164,                         device time, s (PlotJuggler's stamp field)
     "acc_g": {"x":…, "y":…, "z":…}, "gyro_dps": {…}, "mag_gauss": {…},   raw readings, sensor frame
     "quat": {"w":…, "x":…, "y":…, "z":…}, "euler_deg": {"roll":…, "pitch":…, "yaw":…},  sensor→ENU
     "lin_acc_mps2": {…}, "vel_mps": {…}, "pos_m": {…}, "stationary": 0}     ENU, as the results CSV

A sensor without a valid reading in that sample (a compass dropout, a saturated axis) is left out
rather than sent as NaN, which JSON cannot hold. ``seq`` numbers the messages from 0, so a
listener sees any gap the network made. Numbers carry 7 significant digits (the 1056's converters resolve
about 5), the timestamp every digit; the largest message is about 700 bytes, far below one
Ethernet frame, so no datagram is ever fragmented.

UDP never blocks the sender: nothing listening, a full socket buffer or an unreachable host only
count as ``dropped`` (with the reason in ``last_error``), so the live display never waits for the
network.

With a shared key (``UdpStreamer(address, key=…)``, or a target written
``HOST:PORT?key_file=PATH``, see :func:`parse_target`) every message is signed, HMAC-SHA256 in a
last ``"hmac"`` member (``imuscope.core.udp.auth``, docs/udp.md), 76 bytes more.
"""

from __future__ import annotations

import socket
from urllib.parse import parse_qs

import numpy as np

from imuscope.core.frames import quat_to_euler_deg

DEFAULT_PORT = 9870
MAX_DATAGRAM_BYTES = 1200  # below any path's MTU (IPv6's minimum is 1280), so never fragmented

_XYZ = ("x", "y", "z")


def parse_address(text: str) -> tuple[str, int]:
    """``"HOST:PORT"`` (``"[::1]:PORT"`` for IPv6; ``"HOST"`` alone takes DEFAULT_PORT) → (host, port).

    Raises ValueError naming what is wrong."""
    text = text.strip()
    if not text:
        raise ValueError("no address given: write HOST:PORT, e.g. 127.0.0.1:9870")
    if text.startswith("["):
        host, sep, rest = text[1:].partition("]")
        if not sep or (rest and not rest.startswith(":")):
            raise ValueError(f"{text!r}: an IPv6 address is written [ADDRESS]:PORT")
        port_text = rest[1:] if rest else ""
    elif text.count(":") > 1:
        raise ValueError(f"{text!r}: an IPv6 address is written [ADDRESS]:PORT")
    else:
        host, _, port_text = text.partition(":")
    if not host:
        raise ValueError(f"{text!r}: no host before the port")
    if not port_text:
        return host, DEFAULT_PORT
    if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise ValueError(f"{text!r}: the port must be a number from 1 to 65535, not {port_text!r}")
    return host, int(port_text)


def parse_target(text: str) -> tuple[tuple[str, int], str | None]:
    """``"HOST:PORT"`` or ``"HOST:PORT?key_file=PATH"`` (a leading ``udp://`` allowed) → ((host, port),
    the key file or None). Raises ValueError naming what is wrong."""
    text = text.strip()
    if text.startswith("udp://"):
        text = text[len("udp://") :]
    address_text, _, query_text = text.partition("?")
    query = parse_qs(query_text, keep_blank_values=True) if query_text else {}
    unknown = sorted(set(query) - {"key_file"})
    if unknown:
        raise ValueError(f"{text!r}: unknown option {unknown[0]!r} (only key_file=PATH)")
    key_file = query["key_file"][-1] if "key_file" in query else None
    if key_file == "":
        raise ValueError(f"{text!r}: key_file= names no file")
    return parse_address(address_text), key_file


def format_address(address: tuple[str, int]) -> str:
    host, port = address
    return f"[{host}]:{port}" if ":" in host else f"{host}:{port}"


def _number(value: float) -> str:
    return format(value, ".7g")


def _group(names, values) -> str:
    return "{" + ", ".join(f'"{name}": {_number(v)}' for name, v in zip(names, values)) + "}"


def sample_messages(block, results, first_seq: int = 0) -> list[bytes]:
    """One JSON message (UTF-8 bytes) per row of ``block`` and ``results`` (the same samples)."""
    n = len(block)
    if len(results) != n:
        raise ValueError(
            f"{n} samples but {len(results)} results: send each sample with its own result"
        )
    euler = quat_to_euler_deg(results.quat) if n else np.zeros((0, 3))
    columns = {
        "acc_g": (_XYZ, block.acc_g, block.acc_valid),
        "gyro_dps": (_XYZ, block.gyro_dps, block.gyro_valid),
        "mag_gauss": (_XYZ, block.mag_gauss, block.mag_valid),
        "quat": (("w", "x", "y", "z"), results.quat, None),
        "euler_deg": (("roll", "pitch", "yaw"), euler, None),
        "lin_acc_mps2": (_XYZ, results.lin_acc_mps2, None),
        "vel_mps": (_XYZ, results.vel_mps, None),
        "pos_m": (_XYZ, results.pos_m, None),
    }
    # plain Python floats: formatting numpy scalars one by one is several times slower
    rows = {
        key: (names, values.tolist(), None if valid is None else valid.tolist())
        for key, (names, values, valid) in columns.items()
    }
    finite = {
        key: np.isfinite(values).all(axis=1).tolist() for key, (_, values, _) in columns.items()
    }
    times = block.time_s.tolist()
    stationary = results.stationary.tolist()
    messages = []
    for i in range(n):
        parts = [f'"seq": {first_seq + i}', f'"timestamp": {times[i]!r}']
        for key, (names, values, valid) in rows.items():
            if finite[key][i] and (valid is None or valid[i]):
                parts.append(f'"{key}": {_group(names, values[i])}')
        parts.append(f'"stationary": {int(stationary[i])}')
        messages.append(("{" + ", ".join(parts) + "}").encode())
    return messages


class UdpStreamer:
    """Sends each sample's message to ``address`` (host, port), signed with ``key`` (bytes) when
    given. Never blocks, never raises on send."""

    def __init__(self, address: tuple[str, int], key: bytes | None = None):
        host, port = address
        try:
            family, kind, proto, _, sockaddr = socket.getaddrinfo(
                host, port, type=socket.SOCK_DGRAM
            )[0]
        except socket.gaierror as exc:
            raise ValueError(
                f"{format_address(address)}: cannot resolve {host!r}: {exc.strerror}"
            ) from None
        self.address = address
        self.key = key
        self.key_warnings: tuple[
            str, ...
        ] = ()  # about the key file (for_target), for the caller to show
        self._sockaddr = sockaddr
        self._socket = socket.socket(family, kind, proto)
        self._socket.setblocking(False)
        self.sent = 0  # messages handed to the network
        self.dropped = 0  # messages the socket refused (nothing listening, buffer full, no route)
        self.last_error: str | None = None

    @classmethod
    def for_target(cls, text: str) -> "UdpStreamer":
        """A streamer for ``HOST:PORT[?key_file=PATH]``; ValueError (imuscope.core.udp.auth.KeyFileError
        for the key) naming what is wrong."""
        from imuscope.core.udp.auth import read_key_file

        address, key_file = parse_target(text)
        key = read_key_file(key_file) if key_file else None
        streamer = cls(address, key=None if key is None else key.key)
        if key is not None:
            streamer.key_warnings = key.warnings
        return streamer

    @property
    def target(self) -> str:
        return format_address(self.address)

    def send(self, block, results) -> int:
        """Send one message per sample; returns how many went out."""
        went = 0
        messages = sample_messages(block, results, first_seq=self.sent + self.dropped)
        if self.key is not None:
            from imuscope.core.udp.auth import sign

            messages = [sign(message, self.key) for message in messages]
        for message in messages:
            try:
                self._socket.sendto(message, self._sockaddr)
            except (
                OSError
            ) as exc:  # ECONNREFUSED from an earlier datagram, ENOBUFS, EAGAIN, no route
                self.dropped += 1
                self.last_error = exc.strerror or str(exc)
            else:
                went += 1
        self.sent += went
        return went

    def close(self) -> None:
        self._socket.close()

    def __enter__(self) -> "UdpStreamer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
