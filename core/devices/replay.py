"""Replay of a log file as a device: ``replay://PATH?speed=1.0&loop=0``.

The log (any format :func:`imuscope.core.logs.open_log` reads) is streamed in chunks and handed out in
blocks of ~``block_ms`` of data, each delivered when its last sample is due by the log's own
timestamps divided by ``speed``. Downstream it looks like any other device.

Query parameters:

- ``speed`` (default 1): 2 = twice as fast; ``speed=0`` or ``fast=1``: as fast as possible.
- ``loop`` (default 0): at the end start again, times shifted so they stay monotonic (each pass
  continues one sample interval after the previous pass's last sample).
- ``block_ms``: log time per block (default 20 ms × speed when faster than 1, so blocks come
  every ~20 ms of wall time; 1000 ms in fast mode).
- ``start_s``: begin at this log time.

Transport controls for the GUI: :meth:`ReplayDevice.pause`, :meth:`~ReplayDevice.resume`,
:meth:`~ReplayDevice.set_speed`, :meth:`~ReplayDevice.seek`. They may be called from any thread.
A seek emits a ``seek`` event (timestamps may jump back: consumers reset their views). At the
end a non-looping replay emits ``end`` and sets ``exhausted``. A file that turns out bad midway
emits ``error`` with the LogFormatError text (what came before it was delivered) and ends.
"""

from __future__ import annotations

import os
import threading
import time
from urllib.parse import quote, unquote

import numpy as np

from imuscope.core.devices.base import Device
from imuscope.core.devices.registry import query_flag
from imuscope.core.errors import DeviceError, LogFormatError
from imuscope.core.samples import SampleBlock

FAST_BLOCK_MS = 1000.0


def replay_url_for(path, speed: float | None = None, loop: bool = False) -> str:
    """The ``replay://`` URL of a plain path (absolute, percent-quoted so '?' and spaces survive)."""
    url = "replay://" + quote(os.path.abspath(os.fspath(path)), safe="/\\:")
    options = []
    if speed is not None:
        options.append(f"speed={speed:g}")
    if loop:
        options.append("loop=1")
    return url + ("?" + "&".join(options) if options else "")


def open_replay_url(url: str, query: dict, target: str) -> "ReplayDevice":
    """Factory registered for ``replay://`` (see imuscope.core.devices.registry)."""
    path = unquote(target)
    if not path:
        raise DeviceError(f"{url!r}: replay needs a file, e.g. replay:///path/to/log.csv")
    try:
        speed = float(query.get("speed", 1.0))
        block_ms = float(query["block_ms"]) if "block_ms" in query else None
        start_s = float(query["start_s"]) if "start_s" in query else None
    except ValueError as exc:
        raise DeviceError(f"{url!r}: bad replay option ({exc})") from exc
    if query_flag(query, "fast"):
        speed = 0.0
    return ReplayDevice(
        url, path, speed=speed, loop=query_flag(query, "loop"), block_ms=block_ms, start_s=start_s
    )


class ReplayDevice(Device):
    """A log file served as a device, paced by its timestamps × speed (0 = as fast as possible)."""

    def __init__(
        self,
        url: str,
        path,
        speed: float = 1.0,
        loop: bool = False,
        block_ms: float | None = None,
        start_s: float | None = None,
        chunk_samples: int = 4096,
    ):
        super().__init__(url)
        from imuscope.core.logs import open_log

        if not np.isfinite(speed) or speed < 0:
            raise DeviceError(f"{url!r}: speed must be ≥ 0 (0 = as fast as possible), got {speed}")
        self.path = os.fspath(path)
        self.log = open_log(self.path)  # LogFormatError for a bad header: the caller reports it
        self.loop = loop
        self.chunk_samples = chunk_samples
        self._block_ms = block_ms
        self._speed = float(speed)
        self._lock = threading.RLock()
        self._generation = 0  # bumped by every transport change, so a sleeping read gives up
        self._paused = False
        self._start_s = start_s
        self._blocks = None
        self._pending = SampleBlock.empty()
        self._offset_s = 0.0  # added to the log's times (loops)
        self._pass_first_s = None
        self._pass_last_s = None
        self._pass_samples = 0
        self._anchor = None  # (wall monotonic s, delivered time s) that correspond
        self.position_s: float | None = None  # log time of the last sample handed out
        self.error: LogFormatError | None = None
        self._fill_info()

    # --- info ------------------------------------------------------------------------------
    def _fill_info(self) -> None:
        header = self.log.header
        info = self.info
        info.kind = "replay"
        info.is_live = False
        info.name = str(header.get("device") or f"replay of {self.log.format} log")
        info.serial = "" if header.get("serial") is None else str(header.get("serial"))
        info.firmware = "" if header.get("firmware") is None else str(header.get("firmware"))
        for key in ("sample_interval_ms", "data_interval_ms"):
            value = header.get(key)
            if isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0:
                setattr(info, key, float(value))
        if not any(
            isinstance(header.get(k), (int, float))
            for k in ("sample_interval_ms", "data_interval_ms")
        ):
            estimate = self._estimate_interval_ms()  # e.g. x-io files carry no header at all
            if estimate:
                info.sample_interval_ms = info.data_interval_ms = estimate
        calibration = header.get("calibration")
        info.calibration = calibration if isinstance(calibration, dict) else {}

    def _estimate_interval_ms(self) -> float | None:
        """Median positive time step of the first samples, in ms (None when it cannot be told)."""
        try:
            blocks = self.log.iter_blocks(256)
            first = next(blocks, None)
            blocks.close()
        except LogFormatError:
            return None
        if first is None or len(first) < 2:
            return None
        steps = np.diff(first.time_s)
        steps = steps[steps > 0]
        return float(np.median(steps) * 1000.0) if len(steps) else None

    @property
    def header(self) -> dict:
        return self.log.header

    @property
    def end_time_s(self) -> float | None:
        """Log time of the last sample when known without reading the file (slider range), else None."""
        return self.log.end_time_s()

    @property
    def speed(self) -> float:
        return self._speed

    @property
    def paused(self) -> bool:
        return self._paused

    # --- transport -------------------------------------------------------------------------
    def set_speed(self, speed: float) -> None:
        """New speed factor from now on (0 = as fast as possible)."""
        if not np.isfinite(speed) or speed < 0:
            raise ValueError(f"speed must be ≥ 0, got {speed}")
        with self._lock:
            self._speed = float(speed)
            self._anchor = None
            self._generation += 1

    def pause(self) -> None:
        with self._lock:
            self._paused = True
            self._generation += 1

    def resume(self) -> None:
        with self._lock:
            self._paused = False
            self._anchor = None  # pacing restarts from where it stopped
            self._generation += 1

    def seek(self, time_s: float) -> None:
        """Continue from log time ``time_s`` (the log's own clock, before any loop shift)."""
        with self._lock:
            self._close_blocks()
            self._start_s = float(time_s)
            self._pending = SampleBlock.empty()
            self._anchor = None
            self._generation += 1
            if self.exhausted and self.error is None:
                self.exhausted = False
            self.emit("seek", f"seek to {time_s:.3f} s", float(time_s))

    # --- device hooks ----------------------------------------------------------------------
    def _open(self) -> None:
        pass

    def _close(self) -> None:
        with self._lock:
            self._close_blocks()
            self._generation += 1

    def _close_blocks(self) -> None:
        if self._blocks is not None:
            self._blocks.close()  # a generator: closes the file it holds
            self._blocks = None

    def _next_chunk(self) -> bool:
        """Refill ``_pending`` from the log; handles loop and end. False when nothing more comes."""
        while True:
            if self._blocks is None:
                self._blocks = self.log.iter_blocks(self.chunk_samples, start_s=self._start_s)
                self._start_s = None
            try:
                chunk = next(self._blocks, None)
            except LogFormatError as exc:
                self._close_blocks()
                self.error = exc
                self.exhausted = True
                self.emit("error", str(exc), self.position_s)
                return False
            if chunk is not None and len(chunk):
                if self._pass_first_s is None:
                    self._pass_first_s = float(chunk.time_s[0])
                self._pass_last_s = float(chunk.time_s[-1])
                self._pass_samples += len(chunk)
                if self._offset_s:
                    chunk.time_s = chunk.time_s + self._offset_s
                self._pending = chunk
                self.counters.compass_dropouts += int(np.count_nonzero(~chunk.mag_valid))
                return True
            self._close_blocks()
            if self.loop and self._pass_samples > 0:
                interval_s = self._interval_s()
                self._offset_s += (self._pass_last_s - self._pass_first_s) + interval_s
                self._pass_first_s = self._pass_last_s = None
                self._pass_samples = 0
                continue
            self.exhausted = True
            self.emit("end", f"end of {os.path.basename(self.path)}", self.position_s)
            return False

    def _interval_s(self) -> float:
        if self._pass_samples > 1 and self._pass_last_s > self._pass_first_s:
            return (self._pass_last_s - self._pass_first_s) / (self._pass_samples - 1)
        return self.info.sample_interval_ms / 1000.0

    def _take(self, count: int) -> SampleBlock:
        block = self._pending.take(slice(0, count))
        self._pending = self._pending.take(slice(count, None))
        self.position_s = float(block.time_s[-1]) - self._offset_s
        return block

    def _block_s(self) -> float:
        if self._block_ms:
            return self._block_ms / 1000.0
        # ~20 ms of wall time per block whatever the speed: the GUI sees a steady cadence
        return (FAST_BLOCK_MS if self._speed == 0 else 20.0 * max(1.0, self._speed)) / 1000.0

    def _next_due(self) -> tuple[int, float | None]:
        """(samples in the next block, wall time it is due at; None = now, as fast as possible)."""
        times = self._pending.time_s
        count = max(1, int(np.searchsorted(times, times[0] + self._block_s() - 1e-9, side="left")))
        if self._speed == 0:
            return count, None
        if self._anchor is None:
            self._anchor = (time.monotonic(), float(times[0]))
        return count, self._anchor[0] + (float(times[count - 1]) - self._anchor[1]) / self._speed

    def _read(self, timeout_s: float) -> SampleBlock | None:
        deadline = time.monotonic() + max(0.0, timeout_s)
        while True:
            with self._lock:
                if self.exhausted:
                    return None
                generation = self._generation
                if self._paused:
                    wake_at = deadline
                else:
                    if not len(self._pending) and not self._next_chunk():
                        return None
                    count, due = self._next_due()
                    if due is None or due <= time.monotonic():
                        return self._take(count)
                    wake_at = min(due, deadline)
            now = time.monotonic()
            if now >= deadline:
                return None
            self._sleep(wake_at - now, generation)

    def _sleep(self, seconds: float, generation: int) -> None:
        """Sleep in short steps so a transport change (seek, pause, speed) takes effect quickly."""
        end = time.monotonic() + seconds
        while True:
            remaining = end - time.monotonic()
            if remaining <= 0 or self._generation != generation:
                return
            time.sleep(min(remaining, 0.01))
