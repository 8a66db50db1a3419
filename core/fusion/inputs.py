"""Turning a sample block into clean per-sample engine inputs: real Δt, bridged gaps.

- Δt is the device's own per-sample interval (time_s differences). The first sample of a run
  takes the nominal interval. Repeated timestamps (Δt = 0, seen in x-io's gait log) stay 0: such a
  sample adds no rotation. Negative Δt (clock reset) is treated as 0.
- A missing or saturated gyro/accelerometer sample is *bridged*: the last valid reading is held
  and the sample is flagged (``gyro_bridged``, ``acc_bridged``), so no NaN reaches a filter.
- A missing compass sample stays missing: engines do a 6D update for it (``mag_ok`` False).
  ``mag_seen`` tells from which sample on the run has had a compass reading at all: before it
  (and throughout a 6-axis log) no engine can call the field "disturbed".

The small amount of memory needed across blocks (last time, last valid readings) is the
``InputState``, part of every engine's state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imuscope.core.samples import GRAVITY_MPS2, SampleBlock


@dataclass(eq=False)
class EngineInputs:
    """n samples ready for a filter. SI and native units side by side to avoid re-conversion.

    time_s (n,); dt_s (n,) s ≥ 0; gyro_dps (n, 3); acc_g (n, 3); mag_gauss (n, 3) NaN where missing;
    mag_ok, gyro_bridged, acc_bridged (n,) bool; mag_seen_before: an earlier block of the run had
    a compass reading.
    """

    time_s: np.ndarray
    dt_s: np.ndarray
    gyro_dps: np.ndarray
    acc_g: np.ndarray
    mag_gauss: np.ndarray
    mag_ok: np.ndarray
    gyro_bridged: np.ndarray
    acc_bridged: np.ndarray
    mag_seen_before: bool = False

    def __len__(self):
        return int(self.time_s.shape[0])

    @property
    def gyro_radps(self):
        return np.deg2rad(self.gyro_dps)

    @property
    def acc_mps2(self):
        return self.acc_g * GRAVITY_MPS2

    @property
    def mag_microtesla(self):
        return self.mag_gauss * 100.0

    @property
    def mag_seen(self) -> np.ndarray:
        """(n,) bool: this sample or an earlier one of the run had a compass reading."""
        if self.mag_seen_before:
            return np.ones(len(self), bool)
        return np.logical_or.accumulate(self.mag_ok)


def nominal_interval_s(time_s: np.ndarray, default_s: float = 0.004) -> float:
    """Median positive interval of the first 4096 samples, s, rounded to 1 µs (the default with
    fewer than two samples).

    Rounding makes the value the same whether it is taken from a log's first few samples (live)
    or from more of them (batch), so streaming and batch runs build identical filters.
    """
    dt = np.diff(np.asarray(time_s[:4097], dtype=float))
    dt = dt[dt > 0]
    return round(float(np.median(dt)), 6) if dt.size else default_s


def _hold_last_valid(
    values: np.ndarray, valid: np.ndarray, last: np.ndarray | None, fallback: np.ndarray
):
    """Replace invalid rows by the last valid row before them (vectorised forward fill)."""
    n = len(values)
    if valid.all():
        return values, values[-1].copy() if n else last
    index = np.where(valid, np.arange(n), -1)
    np.maximum.accumulate(index, out=index)
    seed = last if last is not None else (values[valid][0] if valid.any() else fallback)
    filled = np.where(index[:, None] >= 0, values[np.maximum(index, 0)], seed)
    return filled, filled[-1].copy()


def rows_finite(values: np.ndarray) -> np.ndarray:
    """(N,) True where all three components are finite (NaN/inf propagate through the sum;
    much faster than ``np.all(np.isfinite(v), axis=1)`` on (N, 3))."""
    return np.isfinite(values[:, 0] + values[:, 1] + values[:, 2])


class InputState:
    """Cross-block memory of input preparation. ``to_dict``/``from_dict`` for engine states."""

    def __init__(self, nominal_dt_s: float | None = None):
        self.nominal_dt_s = nominal_dt_s
        self.last_time_s: float | None = None
        self.last_gyro_dps: np.ndarray | None = None
        self.last_acc_g: np.ndarray | None = None
        self.mag_seen = False

    def prepare(
        self, block: SampleBlock, gyro_offsets_dps=None, need_mag: bool = True
    ) -> EngineInputs:
        t = block.time_s
        if self.nominal_dt_s is None:
            self.nominal_dt_s = nominal_interval_s(t)
        previous = self.last_time_s if self.last_time_s is not None else t[0] - self.nominal_dt_s
        dt = np.diff(t, prepend=previous)
        dt = np.where(np.isfinite(dt), np.maximum(dt, 0.0), self.nominal_dt_s)
        self.last_time_s = float(t[-1])

        gyro_valid = block.gyro_valid & rows_finite(block.gyro_dps)
        acc_valid = block.acc_valid & rows_finite(block.acc_g)
        gyro, self.last_gyro_dps = _hold_last_valid(
            block.gyro_dps, gyro_valid, self.last_gyro_dps, np.zeros(3)
        )
        acc, self.last_acc_g = _hold_last_valid(
            block.acc_g, acc_valid, self.last_acc_g, np.array([0.0, 0.0, 1.0])
        )
        if gyro_offsets_dps is not None:
            gyro = gyro - np.asarray(gyro_offsets_dps, dtype=float)
        if not need_mag:  # the pipeline's own pass needs only Δt, gyro and accelerometer
            n = len(t)
            return EngineInputs(
                t,
                dt,
                gyro,
                acc,
                np.broadcast_to(np.nan, (n, 3)),
                np.zeros(n, bool),
                ~gyro_valid,
                ~acc_valid,
            )
        mag_ok = block.mag_valid & rows_finite(block.mag_gauss)
        mag = (
            block.mag_gauss if mag_ok.all() else np.where(mag_ok[:, None], block.mag_gauss, np.nan)
        )
        seen_before, self.mag_seen = self.mag_seen, self.mag_seen or bool(mag_ok.any())
        return EngineInputs(t, dt, gyro, acc, mag, mag_ok, ~gyro_valid, ~acc_valid, seen_before)

    def follow(self, inputs: EngineInputs) -> None:
        """Step on past ``inputs`` that another InputState prepared (an engine's own) as if this
        one had prepared them: the next block continues from their last time and readings."""
        if len(inputs) == 0:
            return
        if self.nominal_dt_s is None:
            self.nominal_dt_s = nominal_interval_s(inputs.time_s)
        self.last_time_s = float(inputs.time_s[-1])
        self.last_gyro_dps = np.array(inputs.gyro_dps[-1], dtype=float)
        self.last_acc_g = np.array(inputs.acc_g[-1], dtype=float)

    def to_dict(self) -> dict:
        as_list = lambda v: None if v is None else [float(x) for x in v]
        return {
            "nominal_dt_s": self.nominal_dt_s,
            "last_time_s": self.last_time_s,
            "last_gyro_dps": as_list(self.last_gyro_dps),
            "last_acc_g": as_list(self.last_acc_g),
            "mag_seen": self.mag_seen,
        }

    @classmethod
    def from_dict(cls, state: dict) -> "InputState":
        new = cls(state.get("nominal_dt_s"))
        new.last_time_s = state.get("last_time_s")
        as_array = lambda v: None if v is None else np.asarray(v, dtype=float)
        new.last_gyro_dps = as_array(state.get("last_gyro_dps"))
        new.last_acc_g = as_array(state.get("last_acc_g"))
        new.mag_seen = bool(state.get("mag_seen", False))
        return new
