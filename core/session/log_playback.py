"""A log played as a live device is: ``replay://PATH`` → reader thread → ring, read at display rate.

Qt-free. What the calibration wizards read a loaded log through, so that they see it exactly as
they see a device: blocks handed out by the one replay device (``imuscope.core.devices.replay``), paced by
the log's own timestamps × ``speed``, written by a :class:`~imuscope.core.session.reader.ReaderThread` into a
:class:`~imuscope.core.session.ringbuffer.SampleRing`. :meth:`LogPlayback.restart` plays it again (from a time).

    with LogPlayback("walk.csv", speed=50) as playback:
        block, cursor = playback.ring.read_new(0)
"""

from __future__ import annotations

import threading

from imuscope.core.devices.replay import ReplayDevice, replay_url_for
from imuscope.core.session.reader import ReaderThread
from imuscope.core.session.ringbuffer import SampleRing

WIZARD_SPEED = 50.0  # 2 s of log per 40 ms pull: the user sees the capture build up, fast
RING_SAMPLES = (
    250 * 600
)  # ten minutes at 250 Hz: 12 s of wall time at WIZARD_SPEED before a slow reader loses any


class _Arrivals:
    """Listener waking whoever waits for the next block (or the end)."""

    def __init__(self):
        self.event = threading.Event()

    def on_block(self, block) -> None:
        self.event.set()

    def on_stop(self) -> None:
        self.event.set()


class LogPlayback:
    """``path`` (any log :func:`imuscope.core.logs.open_log` reads) played through ``replay://`` into
    ``ring``. ``speed``: × real time (0: as fast as possible); ``block_s``: log time per block
    (default: the replay device's, 20 ms of wall time). Use as a context manager or close()."""

    def __init__(
        self,
        path,
        speed: float = WIZARD_SPEED,
        block_s: float | None = None,
        capacity_samples: int = RING_SAMPLES,
    ):
        self.path = path
        self.url = replay_url_for(path, speed=speed)
        self.speed, self.block_s = float(speed), block_s
        self.ring = SampleRing(capacity_samples)
        self.device: ReplayDevice | None = None
        self.reader: ReaderThread | None = None
        self._arrivals = _Arrivals()
        self._start(None)  # LogFormatError for a bad file, before any thread starts

    def _start(self, start_s: float | None) -> None:
        self.device = ReplayDevice(
            self.url,
            self.path,
            speed=self.speed,
            start_s=start_s,
            block_ms=None if self.block_s is None else 1000.0 * self.block_s,
        )
        self.ring.clear()
        self.reader = ReaderThread(self.device, name="imuscope-log-playback")
        self.reader.add_listener(self.ring)
        self.reader.add_listener(self._arrivals)
        self.reader.start()

    @property
    def header(self) -> dict:
        return self.device.header

    @property
    def finished(self) -> bool:
        """True once the replay has handed out the whole log (or stopped on an error)."""
        return self.reader.finished.is_set()

    @property
    def error(self):
        """The replay's LogFormatError when the file turned out bad midway, else the reader's error."""
        return self.device.error or self.reader.error

    def wait(self, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` for a block (or the end); True when one came."""
        came = self._arrivals.event.wait(timeout_s)
        self._arrivals.event.clear()
        return came

    def pause(self) -> None:
        self.device.pause()

    def resume(self) -> None:
        self.device.resume()

    def restart(self, start_s: float | None = None) -> None:
        """Play again from the start (or from log time ``start_s``) into an emptied ring."""
        self.close()
        self._start(start_s)

    def close(self) -> None:
        """Stop the replay; idempotent."""
        if self.reader is not None:
            self.reader.stop()

    def __enter__(self) -> "LogPlayback":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
