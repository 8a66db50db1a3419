"""The reader thread: pulls blocks from a device and fans them out to listeners.

Listeners are plain objects with ``on_block(block)`` and, optionally, ``on_event(event)`` and
``on_stop()`` — the recorder, the GUI's ring buffer and the live pipeline are all listeners. A
listener that raises is reported and detached; the others keep receiving data. The thread stores
its own error (``error``) instead of dying silently, and ``stop()`` always returns.
"""

from __future__ import annotations

import threading
import time

import numpy as np

from imuscope.core.devices.base import Device, DeviceEvent


class ReaderThread:
    """Runs ``device`` in a background thread. Use as a context manager or start()/stop()."""

    def __init__(self, device: Device, read_timeout_s: float = 0.05, name: str = "imuscope-reader"):
        self.device = device
        self.read_timeout_s = read_timeout_s
        self._listeners: list = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        # Not a daemon: a reader left running is a bug the test suite must see (conftest fails it).
        self._thread = threading.Thread(target=self._run, name=name, daemon=False)
        self.error: BaseException | None = None
        self.listener_errors: list[tuple[object, BaseException]] = []
        self.events: list[DeviceEvent] = []  # every event seen, for status displays and tests
        self.finished = threading.Event()  # set when the device is exhausted or the thread ended

    # --- listeners -------------------------------------------------------------------------
    def add_listener(self, listener) -> None:
        with self._lock:
            self._listeners.append(listener)

    def remove_listener(self, listener) -> None:
        with self._lock:
            if listener in self._listeners:
                self._listeners.remove(listener)
        stop = getattr(listener, "on_stop", None)
        if stop:
            stop()

    def _snapshot(self) -> list:
        with self._lock:
            return list(self._listeners)

    def _call(self, listener, method: str, *args) -> None:
        handler = getattr(listener, method, None)
        if handler is None:
            return
        try:
            handler(*args)
        except Exception as exc:  # a broken listener must not take the others down
            self.listener_errors.append((listener, exc))
            with self._lock:
                if listener in self._listeners:
                    self._listeners.remove(listener)
            self._dispatch_event(DeviceEvent("error", f"{type(listener).__name__} stopped: {exc}"))

    def _dispatch_event(self, event: DeviceEvent) -> None:
        self.events.append(event)
        for listener in self._snapshot():
            self._call(listener, "on_event", event)

    # --- lifecycle -------------------------------------------------------------------------
    def start(self) -> "ReaderThread":
        self._thread.start()
        return self

    @property
    def running(self) -> bool:
        return self._thread.is_alive()

    def stop(self, timeout_s: float = 5.0) -> None:
        """Ask the thread to end, wait for it, close the device. Idempotent."""
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout_s)
        if not self._thread.is_alive():
            self.device.close()

    def wait_finished(self, timeout_s: float | None = None) -> bool:
        return self.finished.wait(timeout_s)

    def __enter__(self) -> "ReaderThread":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def _run(self) -> None:
        try:
            self.device.open()
            while not self._stop.is_set():
                block = self.device.read(self.read_timeout_s)
                for event in self.device.poll_events():
                    self._dispatch_event(event)
                if block is not None:
                    for listener in self._snapshot():
                        self._call(listener, "on_block", block)
                elif self.device.exhausted:
                    break
        except Exception as exc:
            self.error = exc
            self._dispatch_event(DeviceEvent("error", str(exc)))
        finally:
            for event in self.device.poll_events():
                self._dispatch_event(event)
            for listener in self._snapshot():
                self._call(listener, "on_stop")
            self.device.close()
            self.finished.set()


class DeviceTimeLimit:
    """A listener in front of ``listener`` that passes on the first ``seconds`` of device time
    (samples with ``time_s < first + seconds``) and then sets ``done``; events and the stop go
    through unchanged. How ``record --seconds`` gets exactly S seconds of samples from any
    device, however fast it delivers them (a simulator runs ~100× faster than real time)."""

    def __init__(self, listener, seconds: float):
        self.listener = listener
        self.seconds = float(seconds)
        self.start_s: float | None = None
        self.done = threading.Event()

    def on_block(self, block) -> None:
        if self.done.is_set() or len(block) == 0:
            return
        if self.start_s is None:
            self.start_s = float(block.time_s[0])
        keep = int(np.searchsorted(block.time_s, self.start_s + self.seconds, side="left"))
        if keep < len(block):
            block = block[:keep]
            self.done.set()
        if len(block):
            self.listener.on_block(block)

    def on_event(self, event) -> None:
        handler = getattr(self.listener, "on_event", None)
        if handler is not None:
            handler(event)

    def on_stop(self) -> None:
        handler = getattr(self.listener, "on_stop", None)
        if handler is not None:
            handler()


class Fanout:
    """One listener in front of several (each block, event and the stop to every one in turn):
    what a DeviceTimeLimit wraps when its samples go more than one way."""

    def __init__(self, listeners):
        self.listeners = list(listeners)

    def _each(self, method: str, *args) -> None:
        for listener in self.listeners:
            handler = getattr(listener, method, None)
            if handler is not None:
                handler(*args)

    def on_block(self, block) -> None:
        self._each("on_block", block)

    def on_event(self, event) -> None:
        self._each("on_event", event)

    def on_stop(self) -> None:
        self._each("on_stop")


def run_for(
    device: Device,
    seconds: float | None,
    listeners,
    poll_s: float = 0.05,
    until: threading.Event | None = None,
) -> ReaderThread:
    """Run a reader with ``listeners`` until the device ends, ``seconds`` of wall time pass
    (None: no limit) or ``until`` is set."""
    reader = ReaderThread(device)
    for listener in listeners:
        reader.add_listener(listener)
    reader.start()
    deadline = None if seconds is None else time.monotonic() + seconds
    try:
        while not reader.finished.is_set() and not (until is not None and until.is_set()):
            if deadline is not None and time.monotonic() >= deadline:
                break
            reader.finished.wait(poll_s)
    finally:
        reader.stop()
    return reader
