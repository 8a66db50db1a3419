"""Recording: a reader-thread listener that writes the CSV v1 log of interfaces.md.

Blocks are handed to a writer thread of the recorder's own, so a slow disk (an fsync can take
tens of milliseconds) never stalls the reader and the device. The writer flushes every
``flush_interval_s`` (default 0.5 s) and fsyncs at least once a second, so a crash or a power cut
loses at most the last second. A failing disk (full, removed, read-only) stops the recording with
a clear message in ``error`` — what was already written stays a valid log — while the reader and
the live view carry on. On a device reconnect it either continues the same file (the timeline
is already monotonic) or starts a new numbered file, as the user chose. When the device's
corrections change mid-recording (a wizard's result put in force, gyro zeroing), the recording
goes on in the next numbered file under a header that describes them
(:meth:`Recorder.continue_in_new_file`), so every file's header is true of all its samples; each
later file names the one it continues (``continues_from``) and why (``continued_because``).

Markers: with ``markers=True`` the log gets an extra column ``marker`` (interfaces.md allows new
columns): empty, except on the sample recorded next after :meth:`Recorder.add_marker`, which holds
the marker's number (1, 2, …). Readers that do not know the column keep it as an extra, as any
other; the app shows the markers on replay. A note given to a marker (:meth:`Recorder.set_marker_note`,
any time during the recording) goes into the markers file beside the part of the recording that
holds the marker (``imuscope.core.logs.markers``: ``walk.csv.markers.json``), never into the log itself.
"""

from __future__ import annotations

import dataclasses
import queue
import threading
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from imuscope.core import __version__
from imuscope.core.devices.base import DeviceEvent
from imuscope.core.logs.csv_v1_columns import (
    MARKER_COLUMN,
)  # the column belongs to the log format; recording fills it
from imuscope.core.samples import SampleBlock

_CLOSE = object()


@dataclasses.dataclass
class _NextFile:
    """Queue item: the blocks after it go into the next file, under ``header``."""

    header: dict
    reason: str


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

    def __init__(
        self,
        path,
        header: dict,
        flush_interval_s: float = 0.5,
        fsync_interval_s: float = 1.0,
        new_file_on_reconnect: bool = False,
        fsync: bool = True,
        max_queued_samples: int = 250 * 60,
        truth: bool | None = None,
        markers: bool = False,
    ):
        from imuscope.core.logs import CsvV1Writer  # the log format lives with the readers

        self._writer_class = CsvV1Writer
        self.path = Path(path)
        self.header = dict(header)
        self.flush_interval_s = flush_interval_s
        self.fsync_interval_s = fsync_interval_s
        self.new_file_on_reconnect = new_file_on_reconnect
        self.fsync = fsync
        self.paths = [self.path]
        self.error: str | None = None
        self.samples_written = 0
        self._file_samples = 0  # in the file being written
        self._continuation: dict = {}  # header keys of a later file: which one it continues, why
        self.samples_received = 0
        # Back-pressure: a producer faster than the disk (a simulator running flat out) waits
        # rather than piling blocks up in memory. A live 1056 never gets near this.
        self.max_queued_samples = max_queued_samples
        self._queued_samples = 0
        self._queue_room = threading.Condition()
        self._bytes_closed_files = 0
        self._started = time.monotonic()
        # Declaring the columns up front (truth known) makes even a recording killed before its
        # first sample a valid, empty log; None defers them to the first block.
        self.truth = truth
        self.markers = markers
        self.markers_added = 0
        self._pending_markers: list[int] = []
        self._marker_lock = threading.Lock()
        self._marker_notes: dict[int, str] = {}
        self._marker_places: dict[
            int, tuple[Path, float]
        ] = {}  # number → (file, time s) once written
        self.notes_error: str | None = None  # the last markers file that could not be written
        self._writer = self._new_writer(self.path)
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._idle = threading.Event()
        self._idle.set()
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="imuscope-recorder", daemon=False)
        self._thread.start()

    # --- status ----------------------------------------------------------------------------
    @property
    def recording(self) -> bool:
        return not self._closed and self.error is None

    @property
    def elapsed_s(self) -> float:
        return time.monotonic() - self._started

    @property
    def size_on_disk(self) -> int:
        """Bytes of the recording's files on disk now (compressed, for ``.csv.gz``; the last
        file lags its text by what the writer still buffers)."""
        total = 0
        for path in list(self.paths):
            try:
                total += path.stat().st_size
            except OSError:
                pass  # not created yet, or gone with a failing disk
        return total

    @property
    def bytes_written(self) -> int:
        writer = self._writer
        return self._bytes_closed_files + (writer.bytes_written if writer is not None else 0)

    # --- markers ---------------------------------------------------------------------------
    def add_marker(self) -> int:
        """Mark the next sample recorded (any thread); returns the marker's number, 1, 2, …"""
        if not self.markers:
            raise ValueError("this recording was started without a marker column")
        with self._marker_lock:
            self.markers_added += 1
            self._pending_markers.append(self.markers_added)
            return self.markers_added

    def set_marker_note(self, number: int, note: str) -> None:
        """Give marker ``number`` a note (any thread; "" takes it away). It is written beside the
        file that holds the marker as soon as the marker is written; a disk that refuses it
        sets ``notes_error`` and never stops the recording."""
        from imuscope.core.logs.markers import clean_note

        if not 1 <= number <= self.markers_added:
            raise ValueError(f"this recording has no marker {number}")
        with self._marker_lock:
            self._marker_notes[number] = clean_note(note)
            place = self._marker_places.get(number)
            if place is not None:
                self._write_notes(place[0])

    def marker_note(self, number: int) -> str:
        with self._marker_lock:
            return self._marker_notes.get(number, "")

    def _place_markers(self, block: SampleBlock) -> None:
        """Writer thread: note which file and sample time each marker of ``block`` went to."""
        column = block.extra.get(MARKER_COLUMN)
        if column is None:
            return
        at = np.flatnonzero(np.isfinite(column))
        if not len(at):
            return
        path = self.paths[-1]
        with self._marker_lock:
            for i in at:
                self._marker_places[int(column[i])] = (path, float(block.time_s[i]))
            if any(int(column[i]) in self._marker_notes for i in at):
                self._write_notes(path)

    def _write_notes(self, path: Path) -> None:
        """The markers file of one part of the recording (called holding ``_marker_lock``)."""
        from imuscope.core.logs.markers import Marker, save_markers

        markers = [
            Marker(number, time_s, self._marker_notes.get(number, ""), recorded=True)
            for number, (part, time_s) in self._marker_places.items()
            if part == path
        ]
        try:
            save_markers(path, markers, recorded=markers)
        except OSError as exc:
            self.notes_error = (
                f"cannot write the markers' notes beside {path}: {exc.strerror or exc}"
            )

    def _with_markers(self, block: SampleBlock) -> SampleBlock:
        """``block`` with the marker column: the pending markers on its first samples."""
        existing = block.extra.get(
            MARKER_COLUMN
        )  # a replayed log with markers of its own keeps them
        column = (
            np.full(len(block), np.nan) if existing is None else np.array(existing, dtype=float)
        )
        with self._marker_lock:
            marked, self._pending_markers = (
                self._pending_markers[: len(block)],
                self._pending_markers[len(block) :],
            )
        column[: len(marked)] = marked
        return dataclasses.replace(block, extra={**block.extra, MARKER_COLUMN: column})

    # --- listener (reader thread) ----------------------------------------------------------
    def on_block(self, block: SampleBlock) -> None:
        if self.recording and len(block):
            if self.markers:
                block = self._with_markers(block)
            with self._queue_room:
                self._queue_room.wait_for(
                    lambda: self._queued_samples < self.max_queued_samples or not self.recording,
                    timeout=10.0,
                )
                self._queued_samples += len(block)
            self.samples_received += len(block)
            self._idle.clear()
            self._queue.put(block)

    def continue_in_new_file(self, header: dict, reason: str) -> None:
        """Write the blocks received from now on into the next numbered file, under ``header``
        (any thread; call it before the first block the new header is true of). A file that has
        no samples yet is started again under the new header instead."""
        if self.recording:
            self._idle.clear()
            self._queue.put(_NextFile(dict(header), reason))

    def on_event(self, event: DeviceEvent) -> None:
        if self.recording and event.kind in ("disconnected", "reconnected"):
            self._idle.clear()
            self._queue.put(event)

    def on_stop(self) -> None:
        self.close()

    def drain(self, timeout_s: float = 10.0) -> bool:
        """Wait until everything handed over so far is written (and flushed)."""
        return self._idle.wait(timeout_s)

    def close(self, timeout_s: float = 120.0) -> None:
        """Write what is queued, flush, fsync and close the file. Idempotent; never raises."""
        if not self._closed:
            self._closed = True
            self._queue.put(_CLOSE)
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout_s)

    # --- writer thread ---------------------------------------------------------------------
    def _run(self) -> None:
        last_flush = last_fsync = time.monotonic()
        while True:
            try:
                item = self._queue.get(timeout=self.flush_interval_s)
            except queue.Empty:
                item = None
            if item is _CLOSE:
                break
            try:
                if isinstance(item, SampleBlock):
                    if self._writer is not None:
                        self._writer.write(item)
                        self.samples_written += len(item)
                        self._file_samples += len(item)
                        if self.markers:
                            self._place_markers(item)
                    self._release(len(item))
                elif isinstance(item, _NextFile) and self._writer is not None:
                    self.header = item.header
                    self._roll_over(item.reason)
                elif isinstance(item, DeviceEvent) and self._writer is not None:
                    if item.kind == "reconnected" and self.new_file_on_reconnect:
                        self._roll_over("the device was plugged in again")
                    else:
                        last_flush = 0.0  # flush at once: the cable may be gone for good
                now = time.monotonic()
                if self._writer is not None and (
                    now - last_flush >= self.flush_interval_s or self._queue.empty()
                ):
                    self._writer.flush()
                    last_flush = now
                    if self.fsync and now - last_fsync >= self.fsync_interval_s:
                        self._fsync()
                        last_fsync = now
            except OSError as exc:
                self._fail(exc)
                if isinstance(item, SampleBlock):
                    self._release(len(item))
            if self._queue.empty():
                self._idle.set()
        self._finish()
        self._idle.set()

    def _release(self, samples: int) -> None:
        with self._queue_room:
            self._queued_samples -= samples
            self._queue_room.notify_all()

    def _fsync(self) -> None:
        import os

        try:
            os.fsync(self._writer._file.fileno())
        except (AttributeError, ValueError, OSError) as exc:
            if isinstance(exc, OSError) and exc.errno not in (
                None,
                22,
            ):  # EINVAL: not syncable (pipes)
                raise

    def _finish(self) -> None:
        writer, self._writer = self._writer, None
        if writer is None:
            return
        try:
            writer.flush()
            if self.fsync:
                self._writer = writer
                self._fsync()
                self._writer = None
            writer.close()
        except OSError as exc:
            if self.error is None:
                self.error = f"{self.path}: could not finish the log: {exc.strerror or exc}"
            try:
                writer.close()
            except OSError:
                pass
        self._bytes_closed_files += writer.bytes_written

    def _roll_over(self, reason: str) -> None:
        """Go on in the next free numbered file (``name-2.csv``, …; one that exists is skipped)
        under ``self.header``; a file with no samples yet is rewritten in place instead."""
        self._writer.flush()
        if self.fsync:
            self._fsync()  # the finished part is as safe as the rest of the recording
        self._writer.close()
        if self._file_samples == 0:
            self._writer = self._new_writer(self.paths[-1])
            return
        self._bytes_closed_files += self._writer.bytes_written
        previous = self.paths[-1]
        stem = self.path.name.split(".")[0]
        suffix = "".join(self.path.suffixes)
        number = len(self.paths) + 1
        next_path = self.path.with_name(f"{stem}-{number}{suffix}")
        while next_path.exists():  # a log already there is someone's recording: never replaced
            number += 1
            next_path = self.path.with_name(f"{stem}-{number}{suffix}")
        self.paths.append(next_path)
        self._continuation = {"continues_from": previous.name, "continued_because": reason}
        self._writer = self._new_writer(next_path)
        self._file_samples = 0

    def _new_writer(self, path):
        # Columns declared up front (truth known) include the marker column; deferred ones come
        # from the first block, which carries it (see on_block).
        extra = [MARKER_COLUMN] if self.markers and self.truth is not None else None
        return self._writer_class(
            path, {**self.header, **self._continuation}, truth=self.truth, extra_columns=extra
        )

    def _fail(self, exc: OSError) -> None:
        reason = exc.strerror or str(exc)
        self.error = f"recording stopped: cannot write {self.paths[-1]}: {reason}; the samples written before are kept"
        with self._queue_room:
            self._queue_room.notify_all()  # a waiting producer must not wait for a dead disk
        writer, self._writer = self._writer, None
        if writer is None:
            return
        try:
            writer.close()
        except OSError:
            pass  # the disk is gone; what reached it is a valid log up to its last whole line
        else:
            self._bytes_closed_files += writer.bytes_written
