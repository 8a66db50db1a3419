"""A bounded ring of recent samples that the GUI reads at display rate.

The reader thread appends blocks (``on_block``); the GUI asks for what is new since its cursor
(``read_new``) or for the last few seconds (``latest``). Memory is fixed at construction: the
oldest samples are overwritten. Ground truth and extra columns are not kept here.
"""

from __future__ import annotations

import threading

import numpy as np

from imuscope.core.samples import SampleBlock

_VECTORS = ("acc_g", "gyro_dps", "mag_gauss")
_MASKS = ("acc_valid", "gyro_valid", "mag_valid")


class SampleRing:
    """Fixed-capacity store of the latest samples; thread-safe for one writer and many readers."""

    def __init__(self, capacity_samples: int = 250 * 120):
        self.capacity = int(capacity_samples)
        self._time = np.zeros(self.capacity)
        self._vectors = {name: np.full((self.capacity, 3), np.nan) for name in _VECTORS}
        self._masks = {name: np.zeros(self.capacity, bool) for name in _MASKS}
        self._total = 0  # samples ever written; a cursor is a value of this counter
        self._lock = threading.Lock()

    @property
    def total_samples(self) -> int:
        return self._total

    def on_block(self, block: SampleBlock) -> None:
        n = len(block)
        if n == 0:
            return
        if n > self.capacity:
            block = block.take(slice(n - self.capacity, n))
        with self._lock:
            start = self._total % self.capacity
            positions = (start + np.arange(len(block))) % self.capacity
            self._time[positions] = block.time_s
            for name in _VECTORS:
                self._vectors[name][positions] = getattr(block, name)
            for name in _MASKS:
                self._masks[name][positions] = getattr(block, name)
            self._total += n

    def clear(self) -> None:
        with self._lock:
            self._total = 0

    def _gather(self, first: int, stop: int) -> SampleBlock:
        positions = np.arange(first, stop) % self.capacity
        return SampleBlock(
            time_s=self._time[positions].copy(),
            **{name: self._vectors[name][positions].copy() for name in _VECTORS},
            **{name: self._masks[name][positions].copy() for name in _MASKS},
        )

    def read_new(self, cursor: int = 0) -> tuple[SampleBlock, int]:
        """Samples written since ``cursor`` (those still held) and the cursor to pass next time."""
        with self._lock:
            stop = self._total
            first = max(cursor, stop - self.capacity, 0)
            return self._gather(first, stop), stop

    def latest(self, seconds: float | None = None) -> SampleBlock:
        """The most recent ``seconds`` of samples (all that is held when None). Only those are
        copied: the ring may hold many minutes, and the wizards ask for a few seconds a frame."""
        with self._lock:
            stop = self._total
            first = max(stop - self.capacity, 0)
            if seconds is not None and stop > first:
                first = self._first_at_or_after(
                    first, stop, self._time[(stop - 1) % self.capacity] - seconds + 1e-12
                )
            return self._gather(first, stop)

    def _first_at_or_after(self, first: int, stop: int, time_s: float) -> int:
        """The first sample counter in [first, stop) whose time is ≥ ``time_s`` (times rise)."""
        low, high = first, stop
        while low < high:
            middle = (low + high) // 2
            if self._time[middle % self.capacity] < time_s:
                low = middle + 1
            else:
                high = middle
        return low
