"""Sample blocks: the one container in which readings move through imuscope.

A block holds N consecutive samples of the three sensors in the 1056's native units, a validity
mask per sensor, and optional ground truth (simulator output, benchmark conversions). Missing
values are NaN *and* marked invalid; saturated readings keep their clamped value but are marked
invalid. Concatenation, slicing by time and conversion to SI live here and nowhere else.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

GRAVITY_MPS2 = 9.80665
"""Standard gravity: the 1056's accelerometer reports multiples of this."""

GAUSS_PER_TESLA = 1.0e4
MICROTESLA_PER_GAUSS = 100.0

SENSORS = ("acc", "gyro", "mag")
TRUTH_FIELDS = ("true_quat", "true_pos_m", "moving")


def _as_vectors(values, n: int, name: str) -> np.ndarray:
    array = np.full((n, 3), np.nan) if values is None else np.asarray(values, dtype=float)
    if array.shape != (n, 3):
        raise ValueError(f"{name} must have shape ({n}, 3), got {array.shape}")
    return array


def _as_mask(mask, values: np.ndarray, name: str) -> np.ndarray:
    if mask is None:
        return np.all(np.isfinite(values), axis=1)
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != (values.shape[0],):
        raise ValueError(f"{name} must have shape ({values.shape[0]},), got {mask.shape}")
    return mask


@dataclass(eq=False)
class SampleBlock:
    """N samples of a 1056 (or of any 9-axis IMU converted to its units).

    time_s     (N,)   seconds, non-decreasing (device clock, not host arrival time)
    acc_g      (N, 3) specific force in g, sensor frame (+1 g on the up axis at rest)
    gyro_dps   (N, 3) angular rate in °/s, sensor frame
    mag_gauss  (N, 3) magnetic field in gauss, sensor frame
    acc_valid, gyro_valid, mag_valid (N,) bool: reading present and not saturated
    true_quat  (N, 4) optional, sensor→ENU, w-first
    true_pos_m (N, 3) optional, ENU metres
    moving     (N,)   optional bool, True in motion phases (scoring mask)
    extra      dict of name → (N,) arrays: columns kept from a log but not understood
    """

    time_s: np.ndarray
    acc_g: np.ndarray = None
    gyro_dps: np.ndarray = None
    mag_gauss: np.ndarray = None
    acc_valid: np.ndarray = None
    gyro_valid: np.ndarray = None
    mag_valid: np.ndarray = None
    true_quat: np.ndarray | None = None
    true_pos_m: np.ndarray | None = None
    moving: np.ndarray | None = None
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        self.time_s = np.asarray(self.time_s, dtype=float).reshape(-1)
        n = self.time_s.shape[0]
        for sensor in SENSORS:
            values_name = {"acc": "acc_g", "gyro": "gyro_dps", "mag": "mag_gauss"}[sensor]
            values = _as_vectors(getattr(self, values_name), n, values_name)
            setattr(self, values_name, values)
            setattr(
                self,
                f"{sensor}_valid",
                _as_mask(getattr(self, f"{sensor}_valid"), values, f"{sensor}_valid"),
            )
        if self.true_quat is not None:
            self.true_quat = np.asarray(self.true_quat, dtype=float).reshape(n, 4)
        if self.true_pos_m is not None:
            self.true_pos_m = np.asarray(self.true_pos_m, dtype=float).reshape(n, 3)
        if self.moving is not None:
            self.moving = np.asarray(self.moving, dtype=bool).reshape(n)
        self.extra = {name: np.asarray(column).reshape(n) for name, column in self.extra.items()}

    # --- shape -----------------------------------------------------------------------------
    def __len__(self) -> int:
        return int(self.time_s.shape[0])

    @classmethod
    def empty(cls) -> "SampleBlock":
        return cls(time_s=np.zeros(0))

    @property
    def has_truth(self) -> bool:
        return self.true_quat is not None

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0]) if len(self) > 1 else 0.0

    def has_sensor(self, sensor: str) -> bool:
        """True when at least one sample of ``sensor`` ('acc', 'gyro' or 'mag') is valid."""
        return bool(np.any(getattr(self, f"{sensor}_valid")))

    # --- selection -------------------------------------------------------------------------
    def take(self, index) -> "SampleBlock":
        """The samples at ``index`` (a slice, a boolean mask or integer indices)."""
        changes = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "extra":
                changes["extra"] = {k: v[index] for k, v in value.items()}
            elif value is not None:
                changes[f.name] = value[index]
        return replace(self, **changes)

    def slice_time(
        self, start_s: float | None = None, stop_s: float | None = None
    ) -> "SampleBlock":
        """Samples with start_s ≤ time_s < stop_s (either bound may be None)."""
        lo = 0 if start_s is None else int(np.searchsorted(self.time_s, start_s, side="left"))
        hi = len(self) if stop_s is None else int(np.searchsorted(self.time_s, stop_s, side="left"))
        return self.take(slice(lo, hi))

    def __getitem__(self, index) -> "SampleBlock":
        return self.take(index)

    # --- joining ---------------------------------------------------------------------------
    @classmethod
    def concat(cls, blocks) -> "SampleBlock":
        """Join blocks in order. Ground truth and extra columns survive only if all blocks have them."""
        blocks = [b for b in blocks if len(b)]
        if not blocks:
            return cls.empty()
        if len(blocks) == 1:
            return blocks[0]
        joined = {}
        for f in fields(cls):
            values = [getattr(b, f.name) for b in blocks]
            if f.name == "extra":
                common = set.intersection(*(set(v) for v in values))
                joined["extra"] = {
                    k: np.concatenate([v[k] for v in values]) for k in sorted(common)
                }
            elif any(v is None for v in values):
                joined[f.name] = None
            else:
                joined[f.name] = np.concatenate(values)
        return cls(**joined)

    # --- units -----------------------------------------------------------------------------
    def acc_mps2(self) -> np.ndarray:
        """Specific force in m/s², (N, 3)."""
        return self.acc_g * GRAVITY_MPS2

    def gyro_radps(self) -> np.ndarray:
        """Angular rate in rad/s, (N, 3)."""
        return np.deg2rad(self.gyro_dps)

    def mag_microtesla(self) -> np.ndarray:
        """Magnetic field in µT, (N, 3)."""
        return self.mag_gauss * MICROTESLA_PER_GAUSS

    @classmethod
    def from_si(
        cls, time_s, acc_mps2=None, gyro_radps=None, mag_microtesla=None, **kwargs
    ) -> "SampleBlock":
        """Build a block from SI readings (m/s², rad/s, µT), the units of most public datasets."""
        n = len(np.asarray(time_s).reshape(-1))
        return cls(
            time_s=time_s,
            acc_g=None
            if acc_mps2 is None
            else np.asarray(acc_mps2, dtype=float).reshape(n, 3) / GRAVITY_MPS2,
            gyro_dps=None
            if gyro_radps is None
            else np.rad2deg(np.asarray(gyro_radps, dtype=float).reshape(n, 3)),
            mag_gauss=None
            if mag_microtesla is None
            else np.asarray(mag_microtesla, dtype=float).reshape(n, 3) / MICROTESLA_PER_GAUSS,
            **kwargs,
        )

    def dt_s(self) -> np.ndarray:
        """Per-sample interval in s, (N,): time_s[i] − time_s[i−1], the first copied from the second."""
        if len(self) < 2:
            return np.zeros(len(self))
        dt = np.diff(self.time_s)
        return np.concatenate([dt[:1], dt])
