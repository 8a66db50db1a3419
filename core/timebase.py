"""Device time: the 1056's free-running 16-bit millisecond counter turned into a monotonic timeline.

The counter wraps every 65.536 s; differences are taken modulo 2¹⁶ as the vendor library does.
After a replug the counter restarts at 0; :meth:`CounterTimeline.rebase` joins the new run to the
old timeline so time never goes backwards.
"""

from __future__ import annotations

import numpy as np

COUNTER_MODULUS_MS = 1 << 16

MAX_GAP_S = 0.25
"""Longest silence between two samples (s) that processing bridges; a longer one (a replug, a lost
burst of packets) restarts the estimation, and the live plots show it as a gap. At slow data
intervals a silence is longer: see :func:`silence_s`."""

SILENCE_INTERVALS = 3.0
"""At slow data intervals (the 1056 offers up to 1000 ms), a silence is more than this many
intervals: the next event being 1 s away is not a replug."""


def steady_interval_s(time_s, source) -> float:
    """The median step of ``time_s`` (s) when it is positive; else LogFormatError naming
    ``source``: frozen or coarse time stamps (half the steps 0 s) give no sample interval, and
    every analysis that needs one (a calibration, a detector window) would divide by zero."""
    import numpy as np

    from imuscope.core.errors import LogFormatError

    steps = np.diff(np.asarray(time_s, dtype=float))
    interval = float(np.median(steps)) if len(steps) else 0.0
    if not (np.isfinite(interval) and interval > 0):
        frozen = int(np.count_nonzero(steps == 0))
        raise LogFormatError(
            source,
            f"the time stamps do not advance ({frozen:,} of {len(steps):,} steps are 0 s): "
            "no sample interval to work with",
        )
    return interval


def silence_s(interval_s: float | None) -> float:
    """The shortest step between samples (s) that counts as a silence, for a stream whose samples
    are ``interval_s`` apart: MAX_GAP_S, or SILENCE_INTERVALS intervals when that is longer."""
    if interval_s is None or not np.isfinite(interval_s) or interval_s <= 0:
        return MAX_GAP_S
    return max(MAX_GAP_S, SILENCE_INTERVALS * float(interval_s))


def longest_silence(time_s: np.ndarray, interval_s: float) -> tuple[float, float] | None:
    """(its length s, the time s of the sample before it) of the longest silence in ``time_s``
    — a step of at least :func:`silence_s` of ``interval_s`` — or None when there is none."""
    if len(time_s) < 2:
        return None
    steps = np.diff(time_s)
    worst = int(np.argmax(steps))
    if steps[worst] < silence_s(interval_s):
        return None
    return float(steps[worst]), float(time_s[worst])


class CounterTimeline:
    """Accumulates 16-bit ms counter readings into seconds since the first reading."""

    def __init__(self):
        self._last_counter: int | None = None
        self._elapsed_ms = 0
        self._offset_s = 0.0  # added after a rebase (replug)

    @property
    def now_s(self) -> float:
        return self._offset_s + self._elapsed_ms / 1000.0

    def advance(self, counter_ms: int) -> float:
        """Time (s) of a reading carrying ``counter_ms``; the first reading is at 0."""
        counter_ms = int(counter_ms) % COUNTER_MODULUS_MS
        if self._last_counter is not None:
            self._elapsed_ms += (counter_ms - self._last_counter) % COUNTER_MODULUS_MS
        self._last_counter = counter_ms
        return self.now_s

    def advance_many(self, counters_ms: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`advance` over a sequence of counter readings."""
        counters = np.asarray(counters_ms, dtype=np.int64) % COUNTER_MODULUS_MS
        if counters.size == 0:
            return np.zeros(0)
        previous = counters[0] if self._last_counter is None else self._last_counter
        steps = np.diff(np.concatenate([[previous], counters])) % COUNTER_MODULUS_MS
        elapsed = self._elapsed_ms + np.cumsum(steps)
        self._elapsed_ms = int(elapsed[-1])
        self._last_counter = int(counters[-1])
        return self._offset_s + elapsed / 1000.0

    def rebase(self, gap_s: float = 0.0) -> None:
        """The counter restarted (replug): continue after the current time plus ``gap_s``."""
        self._offset_s = self.now_s + max(0.0, gap_s)
        self._elapsed_ms = 0
        self._last_counter = None


def wrap_counter_ms(time_s: np.ndarray) -> np.ndarray:
    """The 16-bit ms counter a 1056 would show at device times ``time_s`` (inverse of the above)."""
    return np.round(np.asarray(time_s) * 1000.0).astype(np.int64) % COUNTER_MODULUS_MS
