"""Gyro zeroing, host-side as the vendor library does it for the 1056 (spec §3.3).

After :meth:`GyroZeroer.start`, the next 2 s of angular rate (from the first sample after the
request to the first sample ≥ 2000 ms later) are averaged per axis into offsets that **replace**
the old ones and are subtracted from every later reading. While zeroing, the reported rate is 0.
Unlike the vendor library, the result is refused — old offsets kept, with the reason — when the
device moved during those 2 s (rate or acceleration varied more than a still 1056's noise allows),
because offsets taken in motion would bias every later reading.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imuscope.core.samples import SampleBlock

ZERO_GYRO_TIME_S = 2.0


@dataclass
class StillnessLimits:
    """How still the device must be while zeroing. The 1056's noise is ~0.1 °/s and ~0.3 mg rms."""

    max_gyro_std_dps: float = 0.5
    max_gyro_excursion_dps: float = 3.0  # largest |rate − mean| of any sample
    max_accel_std_g: float = 0.01
    min_valid_fraction: float = 0.8  # of the samples 2 s at 4 ms should hold


class GyroZeroer:
    """State of host-side gyro zeroing. ``process`` applies the offsets to a block (°/s).

    offsets_dps (3,): subtracted from the gyro readings. status: 'idle', 'zeroing', 'done' or
    'refused'; reason: why the last attempt was refused. on_finished(accepted, message) is called
    when an attempt ends.
    """

    def __init__(
        self,
        offsets_dps=(0.0, 0.0, 0.0),
        limits: StillnessLimits | None = None,
        sample_interval_ms: float = 4.0,
        on_finished=None,
    ):
        self.offsets_dps = np.asarray(offsets_dps, dtype=float).reshape(3).copy()
        self.limits = limits or StillnessLimits()
        self.sample_interval_ms = sample_interval_ms
        self.on_finished = on_finished
        self.status = "idle"
        self.reason = ""
        self._window: list[SampleBlock] = []
        self._mark_s: float | None = None

    @property
    def zeroing(self) -> bool:
        return self.status == "zeroing"

    def start(self) -> bool:
        """Begin zeroing with the next sample. Does nothing (returns False) if already zeroing."""
        if self.zeroing:
            return False
        self.status, self.reason = "zeroing", ""
        self._window, self._mark_s = [], None
        return True

    def set_offsets(self, offsets_dps) -> None:
        self.offsets_dps = np.asarray(offsets_dps, dtype=float).reshape(3).copy()

    def process(self, block: SampleBlock) -> SampleBlock:
        """``block`` with offsets subtracted from gyro_dps (and zero rate while zeroing)."""
        if block is None or not len(block):
            return block
        gyro = block.gyro_dps - self.offsets_dps
        if self.zeroing:
            if self._mark_s is None:
                self._mark_s = float(block.time_s[0])
            done_at = int(
                np.searchsorted(block.time_s, self._mark_s + ZERO_GYRO_TIME_S - 1e-9, side="left")
            )
            inside = min(done_at + 1, len(block))  # samples that belong to the zeroing window
            self._window.append(block.take(slice(0, inside)))
            gyro[:inside] = 0.0
            if done_at < len(block):
                self._finish()
                gyro[inside:] = block.gyro_dps[inside:] - self.offsets_dps
        out = block.take(slice(None))
        out.gyro_dps = gyro
        return out

    def _finish(self) -> None:
        window = SampleBlock.concat(self._window)
        self._window = []
        problem = self._why_not_still(window)
        if problem:
            self.status, self.reason = (
                "refused",
                f"gyro zeroing refused: {problem}; the old offsets are kept",
            )
            accepted = False
        else:
            valid = window.gyro_valid
            self.offsets_dps = window.gyro_dps[valid].mean(axis=0)
            self.status, self.reason = "done", ""
            accepted = True
        if self.on_finished is not None:
            self.on_finished(
                accepted,
                self.reason
                or "gyro zeroed: offsets "
                + ", ".join(f"{v:+.4f}" for v in self.offsets_dps)
                + " °/s",
            )

    def _why_not_still(self, window: SampleBlock) -> str:
        limits = self.limits
        expected = ZERO_GYRO_TIME_S * 1000.0 / self.sample_interval_ms
        valid = window.gyro_valid
        if np.count_nonzero(valid) < limits.min_valid_fraction * expected:
            return f"only {np.count_nonzero(valid)} valid gyro samples in {ZERO_GYRO_TIME_S:g} s (saturated or missing)"
        gyro = window.gyro_dps[valid]
        std = gyro.std(axis=0)
        if std.max() > limits.max_gyro_std_dps:
            return f"the device moved (rate varied by {std.max():.2f} °/s rms > {limits.max_gyro_std_dps} °/s)"
        excursion = np.abs(gyro - gyro.mean(axis=0)).max()
        if excursion > limits.max_gyro_excursion_dps:
            return f"the device moved (rate changed by {excursion:.2f} °/s > {limits.max_gyro_excursion_dps} °/s)"
        acc = window.acc_g[window.acc_valid]
        if len(acc) > 1 and acc.std(axis=0).max() > limits.max_accel_std_g:
            return (
                f"the device moved (acceleration varied by {acc.std(axis=0).max():.3f} g rms "
                f"> {limits.max_accel_std_g} g)"
            )
        return ""
