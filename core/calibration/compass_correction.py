"""The compass correction: ``b = matrix · (m − offset_gauss)``, applied apart from being estimated.

m is the raw field and b the corrected field, both gauss (N, 3), sensor frame. ``matrix`` is the
symmetric soft-iron correction scaled so that |b| equals ``field_gauss`` (the local field).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imuscope.core.errors import CalibrationError

MAX_CONDITION_NUMBER = (
    1e3  # a real sensor's soft iron is a few % to tens of %; beyond: not a calibration
)


@dataclass
class CompassCorrection:
    offset_gauss: np.ndarray  # (3,) hard-iron offset in the raw field's units
    matrix: np.ndarray  # (3, 3) soft-iron correction (gauss → gauss)
    field_gauss: float  # local field strength the corrected field has, G

    def __post_init__(self):
        self.offset_gauss = np.asarray(self.offset_gauss, dtype=float).reshape(3)
        self.matrix = np.asarray(self.matrix, dtype=float).reshape(3, 3)
        self.field_gauss = float(self.field_gauss)

    @classmethod
    def identity(cls, field_gauss: float = 1.0) -> "CompassCorrection":
        return cls(np.zeros(3), np.eye(3), field_gauss)

    def apply(self, raw_gauss: np.ndarray) -> np.ndarray:
        """Corrected field, gauss, same shape as raw_gauss (..., 3)."""
        raw = np.asarray(raw_gauss, dtype=float)
        return (raw - self.offset_gauss) @ self.matrix.T

    def validate(self) -> None:
        """Raise CalibrationError naming the problem if this is not a usable correction."""
        if not (
            np.all(np.isfinite(self.offset_gauss))
            and np.all(np.isfinite(self.matrix))
            and np.isfinite(self.field_gauss)
        ):
            raise CalibrationError("compass correction holds non-finite numbers")
        if self.field_gauss <= 0:
            raise CalibrationError(f"field strength {self.field_gauss:g} G is not positive")
        det = float(np.linalg.det(self.matrix))
        if not det > 0:
            raise CalibrationError(
                f"compass matrix is not invertible or mirrors the axes (det = {det:.3g})"
            )
        cond = float(np.linalg.cond(self.matrix))
        if not cond < MAX_CONDITION_NUMBER:
            raise CalibrationError(
                f"compass matrix is nearly singular (condition number {cond:.3g} "
                f"≥ {MAX_CONDITION_NUMBER:g})"
            )

    def as_dict(self) -> dict:
        return {
            "offset_gauss": self.offset_gauss.tolist(),
            "matrix": self.matrix.tolist(),
            "field_gauss": self.field_gauss,
        }

    @classmethod
    def from_dict(cls, data: dict) -> "CompassCorrection":
        try:
            return cls(data["offset_gauss"], data["matrix"], data["field_gauss"])
        except (KeyError, TypeError, ValueError) as exc:
            raise CalibrationError(
                f"compass correction needs offset_gauss (3), matrix (3×3), field_gauss: {exc}"
            ) from exc
