"""The simulated 1056's error model: every imperfection a real unit has, each switchable.

Defaults are the 1056's figures (noise from its datasheet-level numbers, gyro drift from the
report, compass delay and dropouts from the report and the vendor library). ``None`` in a field
that describes one unit's individual error (bias, hard/soft iron) means "draw it from the seed".
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import numpy as np

# Quantisation steps of the 1056's converters (vendor library constants, phidget1056-usb.md §2.2).
ACC_COUNTS_PER_G = 4369.0
GYRO_COUNTS_PER_DPS = 49.6477
MAG_COUNTS_PER_GAUSS = 4965.0

ACC_RANGE_G = 5.0
GYRO_RANGE_DPS = 400.0
MAG_RANGE_GAUSS = 4.0

# Kraków-like field (the report's lab): |B| ≈ 0.49 G, dip ≈ 66° down.
DEFAULT_FIELD_ENU_GAUSS = (0.0, 0.20, -0.45)


@dataclass(frozen=True)
class ErrorModel:
    """Sensor errors of the simulated device. Units are in the field names."""

    accel_noise_g: float = 280e-6
    gyro_noise_dps: float = 0.095
    mag_noise_gauss: float = 1.1e-3
    gyro_bias_dps: tuple | None = None  # constant part; None: 0.04–0.06 °/s per axis, random sign
    gyro_bias_walk_dps_per_sqrt_s: float = 1e-4  # bias instability (random walk)
    gyro_drift_dps_per_s2: tuple | None = (0.0, 0.0, 0.0)  # linear change of the bias, °/s per s
    accel_bias_g: tuple = (0.0, 0.0, 0.0)
    accel_gain: tuple = (
        1.0,
        1.0,
        1.0,
    )  # scale of each axis (1.002: reads 0.2 % high); the 1056 leaves the factory calibrated
    hard_iron_gauss: tuple | None = None  # None: drawn, up to ±0.1 G per axis
    soft_iron: tuple | None = None  # 3×3 rows; None: identity + symmetric ±5 %
    compass_delay_ms: float = 12.0
    compass_dropouts: bool = True  # ~7 samples (28 ms) without compass each second
    compass_dropout_ms: float = 28.0
    saturation: bool = True
    quantisation: bool = True
    field_enu_gauss: tuple = DEFAULT_FIELD_ENU_GAUSS

    @classmethod
    def ideal(cls, **overrides) -> "ErrorModel":
        """No errors at all: the sensors read the ground truth exactly (then apply overrides)."""
        clean = cls(
            accel_noise_g=0.0,
            gyro_noise_dps=0.0,
            mag_noise_gauss=0.0,
            gyro_bias_dps=(0.0, 0.0, 0.0),
            gyro_bias_walk_dps_per_sqrt_s=0.0,
            gyro_drift_dps_per_s2=(0.0, 0.0, 0.0),
            hard_iron_gauss=(0.0, 0.0, 0.0),
            soft_iron=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
            compass_delay_ms=0.0,
            compass_dropouts=False,
            saturation=False,
            quantisation=False,
        )
        return replace(clean, **overrides)

    def with_(self, **changes) -> "ErrorModel":
        return replace(self, **changes)


@dataclass
class ResolvedErrors:
    """The concrete error values of one simulated unit (what a calibration should recover)."""

    model: ErrorModel
    gyro_bias_dps: np.ndarray
    gyro_drift_dps_per_s2: np.ndarray
    accel_bias_g: np.ndarray
    hard_iron_gauss: np.ndarray
    soft_iron: np.ndarray
    field_enu_gauss: np.ndarray
    extra: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        out = {
            k: (v.tolist() if isinstance(v, np.ndarray) else v)
            for k, v in asdict(self).items()
            if k != "model"
        }
        out["model"] = asdict(self.model)
        return out


def resolve_errors(model: ErrorModel, seed: int) -> ResolvedErrors:
    """Draw the unit-specific errors a model leaves open, reproducibly from ``seed``."""
    rng = np.random.default_rng([seed, 1056])
    if model.gyro_bias_dps is None:
        bias = rng.uniform(0.04, 0.06, 3) * rng.choice([-1.0, 1.0], 3)
    else:
        bias = np.asarray(model.gyro_bias_dps, dtype=float)
    if model.hard_iron_gauss is None:
        hard = rng.uniform(-0.1, 0.1, 3)
    else:
        hard = np.asarray(model.hard_iron_gauss, dtype=float)
    if model.soft_iron is None:
        asym = rng.uniform(-0.05, 0.05, (3, 3))
        soft = np.eye(3) + 0.5 * (asym + asym.T)
    else:
        soft = np.asarray(model.soft_iron, dtype=float).reshape(3, 3)
    drift = (
        np.zeros(3)
        if model.gyro_drift_dps_per_s2 is None
        else np.asarray(model.gyro_drift_dps_per_s2, dtype=float)
    )
    return ResolvedErrors(
        model=model,
        gyro_bias_dps=bias,
        gyro_drift_dps_per_s2=drift,
        accel_bias_g=np.asarray(model.accel_bias_g, dtype=float),
        hard_iron_gauss=hard,
        soft_iron=soft,
        field_enu_gauss=np.asarray(model.field_enu_gauss, dtype=float),
    )
