"""Where a wizard's samples come from: a live ring (device, simulator) or a loaded log.

``WizardFeed(source).pull()`` returns the samples that are new since the last pull. The wizards
call it from a QTimer at display rate (≈25 Hz), never per sample.

- a :class:`core.ringbuffer.SampleRing` (anything with ``read_new(cursor)``): what the reader
  thread wrote since the last pull; the wizard starts at "now" (older samples are ignored);
- anything with only ``latest(seconds)``: the samples newer than the last time seen;
- a :class:`core.samples.SampleBlock` (a loaded log): played from its start, ``seconds_per_pull``
  of log time per pull, so the user sees the capture build up (fast: 2 s per pull ≈ 50× real time).

``raw_of(block)``, when given, turns each pulled block back into raw readings (the host-side
corrections undone, ``core.calibration.raw_readings``): a calibration is measured on what the
sensor gave, never on samples corrected by the calibration it replaces.
"""

from __future__ import annotations

from core.samples import SampleBlock


class WizardFeed:
    def __init__(self, source, seconds_per_pull: float = 2.0, raw_of=None):
        if source is None:
            raise ValueError("no data source: connect a device or the simulator, or open a log")
        self.source = source
        self.raw_of = raw_of
        self.seconds_per_pull = float(seconds_per_pull)
        self.is_log = isinstance(source, SampleBlock)
        self._cursor = None
        self._last_time = None
        self._log_position = 0
        if hasattr(source, "read_new") and not self.is_log:
            self._cursor = source.total_samples if hasattr(source, "total_samples") else 0

    @property
    def exhausted(self) -> bool:
        """True once a loaded log has been delivered completely (a live source never is)."""
        return self.is_log and self._log_position >= len(self.source)

    def restart(self) -> None:
        self._log_position = 0
        self._last_time = None
        if self._cursor is not None:
            self._cursor = self.source.total_samples if hasattr(self.source, "total_samples") else 0

    def pull(self) -> SampleBlock:
        block = self._pull_new()
        return self.raw_of(block) if self.raw_of is not None and len(block) else block

    def _pull_new(self) -> SampleBlock:
        if self.is_log:
            block = self.source
            if self._log_position >= len(block):
                return SampleBlock.empty()
            start_s = block.time_s[self._log_position]
            stop = int(block.time_s.searchsorted(start_s + self.seconds_per_pull, side="left"))
            stop = max(stop, self._log_position + 1)
            out = block.take(slice(self._log_position, stop))
            self._log_position = stop
            return out
        if self._cursor is not None:
            block, self._cursor = self.source.read_new(self._cursor)
            return block
        block = self.source.latest(5.0)
        if self._last_time is not None and len(block):
            block = block.take(block.time_s > self._last_time)
        if len(block):
            self._last_time = float(block.time_s[-1])
        return block
