"""Results of the pipeline: attitude, gravity-free acceleration, velocity and position per sample.

The column layout of the results CSV (interfaces.md, "Results file") is defined here, with the
diagnostics that follow the fixed columns.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

RESULT_COLUMNS = (
    "time_s",
    "qw",
    "qx",
    "qy",
    "qz",
    "lin_acc_x_mps2",
    "lin_acc_y_mps2",
    "lin_acc_z_mps2",
    "vel_x_mps",
    "vel_y_mps",
    "vel_z_mps",
    "pos_x_m",
    "pos_y_m",
    "pos_z_m",
    "stationary",
)


@dataclass(eq=False)
class Results:
    """N results, world frame ENU.

    time_s        (N,)   s
    quat          (N, 4) sensor→ENU, w-first
    lin_acc_mps2  (N, 3) acceleration without gravity, m/s²
    vel_mps       (N, 3) m/s
    pos_m         (N, 3) m
    stationary    (N,)   bool, as the zero-velocity detector saw it
    diagnostics   name → (N,) or (N, k) arrays: gyro_bias_dps, mag_disturbed, acc_rejected, flags…
    """

    time_s: np.ndarray
    quat: np.ndarray
    lin_acc_mps2: np.ndarray
    vel_mps: np.ndarray
    pos_m: np.ndarray
    stationary: np.ndarray
    diagnostics: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return int(np.asarray(self.time_s).shape[0])

    @classmethod
    def empty(cls) -> "Results":
        return cls(
            np.zeros(0),
            np.zeros((0, 4)),
            np.zeros((0, 3)),
            np.zeros((0, 3)),
            np.zeros((0, 3)),
            np.zeros(0, bool),
        )

    def take(self, index) -> "Results":
        changes = {
            f.name: getattr(self, f.name)[index] for f in fields(self) if f.name != "diagnostics"
        }
        changes["diagnostics"] = {k: v[index] for k, v in self.diagnostics.items()}
        return replace(self, **changes)

    @classmethod
    def concat(cls, parts) -> "Results":
        parts = [p for p in parts if len(p)]
        if not parts:
            return cls.empty()
        if len(parts) == 1:  # nothing to join: no copy of a long recording's rows
            return parts[0]
        joined = {
            f.name: np.concatenate([getattr(p, f.name) for p in parts])
            for f in fields(cls)
            if f.name != "diagnostics"
        }
        common = set.intersection(*(set(p.diagnostics) for p in parts))
        joined["diagnostics"] = {
            k: np.concatenate([p.diagnostics[k] for p in parts]) for k in sorted(common)
        }
        return cls(**joined)

    def fixed_columns(self) -> np.ndarray:
        """(N, 15) array in RESULT_COLUMNS order."""
        return np.column_stack(
            [
                self.time_s,
                self.quat,
                self.lin_acc_mps2,
                self.vel_mps,
                self.pos_m,
                self.stationary.astype(float),
            ]
        )
