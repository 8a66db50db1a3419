"""The data interval, host-side as the vendor library does it for the 1056 (spec §3.2). Every
backend that plays a 1056 (the USB driver, the simulator) validates the interval with it; what
shows events (the driver's ``read_averaged``, the app's live view) groups with it.

The device always samples every 4 ms; the data interval only decides how the host groups samples
into events:

- 4 ms: every sample is its own event (delivered in blocks, as the vendor delivers arrays).
- 8…1000 ms in steps of 8: an event fires when (newest sample time − last event time) ≥ interval,
  and its value is the mean of every sample buffered since the last event, per axis, rounded to 5
  decimals. Missing values (compass gaps, NaN) are left out of the mean; an axis with none is
  missing. Saturated values (finite, marked invalid) are averaged at their clamped value, as the
  vendor does, and mark the event invalid.

The rule is applied sample by sample, so the result does not depend on how the stream was cut
into blocks. :class:`DataIntervalAverager` is a plain stage (``process(block) -> block``) that any
backend can use; :class:`AveragingListener` wraps it as a reader-thread listener.
"""

from __future__ import annotations

import numpy as np

from imuscope.core.errors import DeviceError
from imuscope.core.samples import SampleBlock

FASTEST_INTERVAL_MS = 4
SLOWEST_INTERVAL_MS = 1000
INTERVAL_STEP_MS = 8
ROUND_DECIMALS = 5
_EPSILON_S = 1e-9  # sample times are sums of ms: compare with a tolerance, not exactly


class DataIntervalError(DeviceError, ValueError):
    """A data interval the 1056 does not accept (4, or 8…1000 ms in steps of 8)."""


def validate_interval_ms(interval_ms) -> int:
    """The interval as an int if the vendor library accepts it (phidget21 rule), else DataIntervalError."""
    try:
        value = float(interval_ms)
    except (TypeError, ValueError):
        raise DataIntervalError(
            f"data interval {interval_ms!r} is not a number of ms: use 4, or 8 to 1000 ms in steps of 8"
        ) from None
    if value == FASTEST_INTERVAL_MS:
        return FASTEST_INTERVAL_MS
    if (
        value.is_integer()
        and INTERVAL_STEP_MS <= value <= SLOWEST_INTERVAL_MS
        and int(value) % INTERVAL_STEP_MS == 0
    ):
        return int(value)
    raise DataIntervalError(
        f"data interval {interval_ms} ms is not accepted: use 4, or 8 to 1000 ms in steps of 8"
    )


def coerce_interval_ms(interval_ms: float) -> int:
    """The nearest accepted interval (phidget22 rule: below 8 → 4, else the nearest multiple of 8)."""
    value = float(interval_ms)
    if value < INTERVAL_STEP_MS:
        return FASTEST_INTERVAL_MS
    steps = int(np.floor(value / INTERVAL_STEP_MS + 0.5))
    return int(min(SLOWEST_INTERVAL_MS, max(INTERVAL_STEP_MS, steps * INTERVAL_STEP_MS)))


def _mean_ignoring_missing(values: np.ndarray, valid: np.ndarray):
    """Mean over finite rows of values (k, 3); (mean (3,), valid: bool)."""
    finite = np.all(np.isfinite(values), axis=1)
    if not finite.any():
        return np.full(3, np.nan), False
    mean = np.round(values[finite].mean(axis=0), ROUND_DECIMALS)
    return mean, bool(np.all(valid[finite]))


class DataIntervalAverager:
    """Groups a 4 ms sample stream into events at the chosen data interval (see module docstring).

    interval_ms: 4, or 8…1000 in steps of 8 (validated). sample_interval_ms: the stream's native
    interval (4 on the 1056), used to place the first event window.
    """

    def __init__(self, interval_ms: float = 8, sample_interval_ms: float = 4.0):
        self.sample_interval_ms = float(sample_interval_ms)
        self._interval_ms = validate_interval_ms(interval_ms)
        self.reset()

    @property
    def interval_ms(self) -> int:
        return self._interval_ms

    @interval_ms.setter
    def interval_ms(self, value: float) -> None:
        self._interval_ms = validate_interval_ms(value)

    def reset(self) -> None:
        """Forget buffered samples and the last event time (e.g. after a seek in a replay)."""
        self._pending = SampleBlock.empty()
        self._last_event_s: float | None = None

    def process(self, block: SampleBlock) -> SampleBlock:
        """The events completed by ``block`` (possibly none), as a SampleBlock stamped at each event."""
        if block is None or not len(block):
            return SampleBlock.empty()
        if self._last_event_s is None:
            self._last_event_s = float(block.time_s[0]) - self.sample_interval_ms / 1000.0
        if self._interval_ms == FASTEST_INTERVAL_MS:
            self._last_event_s = float(block.time_s[-1])
            return block
        pending = SampleBlock.concat([self._pending, block])
        interval_s = self._interval_ms / 1000.0
        events = []
        start = 0
        times = pending.time_s
        while start < len(pending):
            fire = int(
                np.searchsorted(times, self._last_event_s + interval_s - _EPSILON_S, side="left")
            )
            fire = max(fire, start)
            if fire >= len(pending):
                break
            events.append(self._average(pending, start, fire + 1))
            self._last_event_s = float(times[fire])
            start = fire + 1
        self._pending = pending.take(slice(start, None))
        return SampleBlock.concat(events) if events else SampleBlock.empty()

    @staticmethod
    def _average(block: SampleBlock, start: int, stop: int) -> SampleBlock:
        window = block.take(slice(start, stop))
        acc, acc_valid = _mean_ignoring_missing(window.acc_g, window.acc_valid)
        gyro, gyro_valid = _mean_ignoring_missing(window.gyro_dps, window.gyro_valid)
        mag, mag_valid = _mean_ignoring_missing(window.mag_gauss, window.mag_valid)
        last = slice(len(window) - 1, len(window))
        return SampleBlock(
            time_s=window.time_s[last],
            acc_g=acc[None],
            gyro_dps=gyro[None],
            mag_gauss=mag[None],
            acc_valid=[acc_valid],
            gyro_valid=[gyro_valid],
            mag_valid=[mag_valid],
            true_quat=None if window.true_quat is None else window.true_quat[last],
            true_pos_m=None if window.true_pos_m is None else window.true_pos_m[last],
            moving=None if window.moving is None else window.moving[last],
        )


class AveragingListener:
    """A reader-thread listener that forwards events at ``interval_ms`` to another listener."""

    def __init__(self, downstream, interval_ms: float = 8):
        self.downstream = downstream
        self.averager = DataIntervalAverager(interval_ms)

    def on_block(self, block: SampleBlock) -> None:
        events = self.averager.process(block)
        if len(events):
            self.downstream.on_block(events)

    def on_event(self, event) -> None:
        if hasattr(self.downstream, "on_event"):
            self.downstream.on_event(event)

    def on_stop(self) -> None:
        if hasattr(self.downstream, "on_stop"):
            self.downstream.on_stop()
