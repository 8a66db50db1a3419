"""Where a wizard's samples come from: the ring a reader thread fills, from a device or a log.

``WizardFeed(source).pull()`` returns the samples that are new since the last pull. The wizards
call it from a QTimer at display rate (≈25 Hz), never per sample.

- a :class:`imuscope.core.session.ringbuffer.SampleRing` (anything with ``read_new(cursor)``): what the reader
  thread of the live device (or simulator) wrote since the last pull; the wizard starts at "now";
- anything with only ``latest(seconds)``: the samples newer than the last time seen;
- a :class:`imuscope.core.session.log_playback.LogPlayback` (a loaded log, played through ``replay://``
  into its own ring, as a device would be): read from its start, :meth:`restart` plays it again.

``raw_of(block)``, when given, turns each pulled block back into raw readings (the host-side
corrections undone, ``imuscope.core.calibration.raw_readings``): a calibration is measured on what the
sensor gave, never on samples corrected by the calibration it replaces.
"""

from __future__ import annotations

from imuscope.core.samples import SampleBlock
from imuscope.core.session.log_playback import LogPlayback


class WizardFeed:
    def __init__(self, source, raw_of=None):
        if source is None:
            raise ValueError("no data source: connect a device or the simulator, or open a log")
        self.playback = source if isinstance(source, LogPlayback) else None
        self.ring = source.ring if self.playback is not None else source
        self.raw_of = raw_of
        self._whole_log: SampleBlock | None = None
        self._cursor = None
        self._last_time = None
        self.restart()

    @property
    def is_log(self) -> bool:
        return self.playback is not None

    @property
    def exhausted(self) -> bool:
        """True once a log has been delivered completely (a live source never is)."""
        return self.is_log and self.playback.finished and self._cursor >= self.ring.total_samples

    def restart(self, start_s: float | None = None) -> None:
        """From now on: a live source's next samples; a log played again from its start (or
        from log time ``start_s``)."""
        self._last_time = None
        if self.playback is not None:
            if (
                self._cursor is not None
            ):  # not the first start: the playback began in its constructor
                self.playback.restart(start_s)
            self._cursor = 0
        elif hasattr(self.ring, "read_new"):
            self._cursor = getattr(self.ring, "total_samples", 0)

    def pull(self) -> SampleBlock:
        block = self._pull_new()
        return self.raw_of(block) if self.raw_of is not None and len(block) else block

    def _pull_new(self) -> SampleBlock:
        if self._cursor is not None:
            block, self._cursor = self.ring.read_new(self._cursor)
            return block
        block = self.ring.latest(5.0)
        if self._last_time is not None and len(block):
            block = block.take(block.time_s > self._last_time)
        if len(block):
            self._last_time = float(block.time_s[-1])
        return block

    def wait(self, timeout_s: float) -> None:
        """Wait (up to ``timeout_s``) for a log's next block; a live source's come at their own pace."""
        if (
            self.playback is not None
            and not self.exhausted
            and self._cursor >= self.ring.total_samples
        ):
            self.playback.wait(timeout_s)

    def whole_log(self) -> SampleBlock:
        """Every sample of the log as recorded, read once: what a wizard analyses before it plays
        (where a log holds still)."""
        if self._whole_log is None:
            from imuscope.core.logs import open_log

            self._whole_log = open_log(self.playback.path).read_all()
        return self._whole_log

    def pause(self) -> None:
        if self.playback is not None:
            self.playback.pause()

    def resume(self) -> None:
        if self.playback is not None:
            self.playback.resume()

    def close(self) -> None:
        """Stop a log's playback (idempotent); a live source belongs to whoever opened it."""
        if self.playback is not None:
            self.playback.close()
