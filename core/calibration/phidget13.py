"""The vendor's 13-number compass correction, applied host-side as its library does (spec §3.4).

The 13 Phidget numbers (magField, offset0..2, gain0..2, T0..T5, in that order) define
B' = magField · M · (B − offset) with M's rows [gain0, T0, T1], [T2, gain1, T3], [T4, T5, gain2],
B in gauss. The 1056 stores nothing: the driver re-applies the correction on every attach. The
correction is affine, so applying it per 4 ms sample and then averaging equals the vendor's
averaging first.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imuscope.core.errors import CalibrationError

PHIDGET13_NAMES = (
    "magField",
    "offset0",
    "offset1",
    "offset2",
    "gain0",
    "gain1",
    "gain2",
    "T0",
    "T1",
    "T2",
    "T3",
    "T4",
    "T5",
)
# The vendor library's validity ranges (identical in phidget21 2.1.7/2.1.8 and phidget22 1.10)
RANGES = {"magField": (0.1, 1000.0), "offset": (-5.0, 5.0), "gain": (0.0, 15.0), "T": (-5.0, 5.0)}
_MIN_ABS_DETERMINANT = 1e-9


@dataclass(frozen=True)
class Phidget13Correction:
    """magField (gauss, local total field), offset_gauss (3), gain (3), transform T0..T5 (6)."""

    mag_field: float = 1.0
    offset_gauss: tuple = (0.0, 0.0, 0.0)
    gain: tuple = (1.0, 1.0, 1.0)
    transform: tuple = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    @classmethod
    def identity(cls) -> "Phidget13Correction":
        """The reset value: magField 1, offsets 0, gains 1, T 0 (no change to the field)."""
        return cls()

    @classmethod
    def from_phidget13(cls, values) -> "Phidget13Correction":
        """From the 13 numbers, as a sequence in vendor order or a dict keyed magField, offset0, …, T5.

        Validated: raises CalibrationError naming the parameter, its value and the allowed range.
        """
        if isinstance(values, dict):
            missing = [name for name in PHIDGET13_NAMES if name not in values]
            if missing:
                raise CalibrationError(f"compass correction lacks {', '.join(missing)}")
            values = [values[name] for name in PHIDGET13_NAMES]
        try:
            numbers = [float(v) for v in values]
        except (TypeError, ValueError) as exc:
            raise CalibrationError(f"compass correction values must be numbers: {exc}") from exc
        if len(numbers) != 13:
            raise CalibrationError(
                f"compass correction needs 13 numbers ({', '.join(PHIDGET13_NAMES)}), got {len(numbers)}"
            )
        correction = cls(numbers[0], tuple(numbers[1:4]), tuple(numbers[4:7]), tuple(numbers[7:13]))
        correction.validate()
        return correction

    @classmethod
    def from_matrix(cls, matrix, offset_gauss, field_gauss: float) -> "Phidget13Correction":
        """From the calibration JSON form: corrected = matrix · (B − offset), matrix = magField · M."""
        matrix = np.asarray(matrix, dtype=float).reshape(3, 3)
        m = matrix / float(field_gauss)
        correction = cls(
            float(field_gauss),
            tuple(float(v) for v in np.reshape(offset_gauss, 3)),
            (m[0, 0], m[1, 1], m[2, 2]),
            (m[0, 1], m[0, 2], m[1, 0], m[1, 2], m[2, 0], m[2, 1]),
        )
        correction.validate()
        return correction

    def as_phidget13(self) -> dict:
        values = [self.mag_field, *self.offset_gauss, *self.gain, *self.transform]
        return {name: float(value) for name, value in zip(PHIDGET13_NAMES, values)}

    @property
    def m(self) -> np.ndarray:
        """M (3, 3): rows [gain0, T0, T1], [T2, gain1, T3], [T4, T5, gain2]."""
        g, t = self.gain, self.transform
        return np.array([[g[0], t[0], t[1]], [t[2], g[1], t[3]], [t[4], t[5], g[2]]], dtype=float)

    @property
    def matrix(self) -> np.ndarray:
        """magField · M, the matrix of the calibration JSON form."""
        return self.mag_field * self.m

    @property
    def is_identity(self) -> bool:
        return self == Phidget13Correction.identity()

    def validate(self) -> None:
        """Raise CalibrationError (with the reason) unless every value is in the vendor's range and M is invertible."""
        checks = [("magField", self.mag_field, RANGES["magField"])]
        checks += [(f"offset{i}", v, RANGES["offset"]) for i, v in enumerate(self.offset_gauss)]
        checks += [(f"gain{i}", v, RANGES["gain"]) for i, v in enumerate(self.gain)]
        checks += [(f"T{i}", v, RANGES["T"]) for i, v in enumerate(self.transform)]
        for name, value, (low, high) in checks:
            if not np.isfinite(value) or not low <= value <= high:
                raise CalibrationError(
                    f"compass correction {name} = {value:g} is outside the allowed range {low:g} … {high:g}"
                )
        determinant = float(np.linalg.det(self.m))
        if abs(determinant) < _MIN_ABS_DETERMINANT:
            raise CalibrationError(
                f"compass correction matrix is not invertible (determinant {determinant:.3g}): "
                "it would collapse the field onto a plane or a line"
            )

    def apply(self, mag_gauss, valid=None) -> np.ndarray:
        """B' (N, 3) gauss for B (N, 3) gauss; rows not ``valid`` (or NaN) are returned unchanged."""
        mag = np.asarray(mag_gauss, dtype=float).reshape(-1, 3)
        if self.is_identity:
            return mag.copy()
        corrected = (mag - np.asarray(self.offset_gauss)) @ self.matrix.T
        keep = np.all(np.isfinite(mag), axis=1)
        if valid is not None:
            keep &= np.asarray(valid, dtype=bool)
        return np.where(keep[:, None], corrected, mag)
