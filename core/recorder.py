"""Recording: a reader-thread listener that writes the CSV v1 log of interfaces.md.

It flushes (and fsyncs) at least every ``flush_interval_s`` (default 0.5 s), so a crash or a power
cut loses at most the last second. A failing disk (full, removed, read-only) stops the recording
with a clear message in ``error`` — what was already written stays a valid log — while the reader
and the live view carry on. On a device reconnect it either continues the same file (the
timeline is already monotonic) or starts a new numbered file, as the user chose.
"""

from __future__ import annotations

import time
from datetime import datetime, timezone
from pathlib import Path

from core import __version__
from core.devices.base import DeviceEvent
from core.samples import SampleBlock


def log_header(device_info_header: dict, extra: dict | None = None) -> dict:
    """The header keys every recording carries: the device's own plus app version and start time."""
    header = {"device": "PhidgetSpatial 3/3/3 1056"}
    header.update(device_info_header)
    header["app_version"] = f"imuscope {__version__}"
    header["recorded_at"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
    if extra:
        header.update(extra)
    return header


class Recorder:
    """Writes every block it receives to ``path`` (``.csv`` or ``.csv.gz``)."""

    def __init__(self, path, header: dict, flush_interval_s: float = 0.5, new_file_on_reconnect: bool = False,
                 fsync: bool = True):
        from core.logs import CsvV1Writer  # the log format lives with the readers

        self._writer_class = CsvV1Writer
        self.path = Path(path)
        self.header = dict(header)
        self.flush_interval_s = flush_interval_s
        self.new_file_on_reconnect = new_file_on_reconnect
        self.fsync = fsync
        self.paths = [self.path]
        self.error: str | None = None
        self.samples_written = 0
        self._bytes_closed_files = 0
        self._started = time.monotonic()
        self._last_flush = self._started
        self._writer = CsvV1Writer(self.path, self.header, fsync=fsync)

    # --- status ----------------------------------------------------------------------------
    @property
    def recording(self) -> bool:
        return self._writer is not None and self.error is None

    @property
    def elapsed_s(self) -> float:
        return time.monotonic() - self._started

    @property
    def bytes_written(self) -> int:
        current = self._writer.bytes_written if self._writer is not None else 0
        return self._bytes_closed_files + current

    # --- listener --------------------------------------------------------------------------
    def on_block(self, block: SampleBlock) -> None:
        if not self.recording:
            return
        try:
            self._writer.write(block)
            self.samples_written += len(block)
            now = time.monotonic()
            if now - self._last_flush >= self.flush_interval_s:
                self._writer.flush()
                self._last_flush = now
        except OSError as exc:
            self._fail(exc)

    def on_event(self, event: DeviceEvent) -> None:
        if not self.recording:
            return
        try:
            if event.kind == "disconnected":
                self._writer.flush()
            elif event.kind == "reconnected" and self.new_file_on_reconnect:
                self._roll_over()
        except OSError as exc:
            self._fail(exc)

    def on_stop(self) -> None:
        self.close()

    def close(self) -> None:
        """Flush and close the file. Idempotent; never raises for a failing disk."""
        writer, self._writer = self._writer, None
        if writer is None:
            return
        try:
            writer.close()
        except OSError as exc:
            if self.error is None:
                self.error = f"{self.path}: could not finish the log: {exc.strerror or exc}"
        self._bytes_closed_files += writer.bytes_written

    # --- internals -------------------------------------------------------------------------
    def _roll_over(self) -> None:
        self._writer.close()
        self._bytes_closed_files += self._writer.bytes_written
        stem = self.path.name.split(".")[0]
        suffix = "".join(self.path.suffixes)
        next_path = self.path.with_name(f"{stem}-{len(self.paths) + 1}{suffix}")
        self.paths.append(next_path)
        self._writer = self._writer_class(next_path, self.header, fsync=self.fsync)

    def _fail(self, exc: OSError) -> None:
        reason = exc.strerror or str(exc)
        self.error = f"recording stopped: cannot write {self.paths[-1]}: {reason}; the samples written before are kept"
        writer, self._writer = self._writer, None
        try:
            writer.close()
        except OSError:
            pass  # the disk is gone; what reached it is a valid log up to its last whole line
        else:
            self._bytes_closed_files += writer.bytes_written
