"""A UDP socket on a free local port that keeps the JSON messages it receives, as PlotJuggler's
UDP server would (the ``udp_listener`` fixture)."""

from __future__ import annotations

import json
import socket
import threading


def strict_json(data: bytes) -> dict:
    """The message as JSON, refusing NaN and Infinity, which JSON does not have."""

    def refuse(name):
        raise AssertionError(f"{name} in a message: not JSON")

    return json.loads(data, parse_constant=refuse)


class UdpListener:
    def __init__(self):
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.bind(("127.0.0.1", 0))
        self.address = f"127.0.0.1:{self.socket.getsockname()[1]}"
        self.messages: list[dict] = []
        self._thread: threading.Thread | None = None

    def take(self, count: int, timeout_s: float = 5.0) -> list[dict]:
        """Wait for the next ``count`` messages."""
        self.socket.settimeout(timeout_s)
        got = [strict_json(self.socket.recvfrom(4096)[0]) for _ in range(count)]
        self.messages += got
        return got

    def poll(self) -> int:
        """Keep whatever has arrived, without waiting; returns how many messages there are now."""
        self.socket.setblocking(False)
        while True:
            try:
                self.messages.append(strict_json(self.socket.recvfrom(4096)[0]))
            except BlockingIOError:
                return len(self.messages)

    def drain_in_background(self) -> None:
        """Receive in a thread until nothing has come for a second after the first message, or
        for 60 s before it (a command running in another process); ``join()`` waits for it."""

        def run():
            self.socket.settimeout(1.0)
            silent_s = 0.0
            while silent_s < 60.0:
                try:
                    self.messages.append(strict_json(self.socket.recvfrom(4096)[0]))
                except socket.timeout:
                    if self.messages:
                        return
                    silent_s += 1.0

        self._thread = threading.Thread(target=run, name="udp-listener")
        self._thread.start()

    def join(self, timeout_s: float = 120.0) -> list[dict]:
        self._thread.join(timeout_s)
        return self.messages

    def close(self) -> None:
        self.socket.close()
