"""The shared PyShoe Vicon trials (``../shared/data/pyshoe``) as SampleBlocks, and PyShoe's metric.

    for trial in pyshoe_trials(): trial.name, trial.block, trial.truth_enu_m, trial.pyshoe_error_m

``imu`` (N, 6): accelerometer m/s² then gyroscope rad/s, sensor frame; ``ts`` (1, N) s; ``gt``
(N, 3) Vicon position, its x/y mirrored against a right-handed z-up frame: ENU = gt · (1, −1, 1).
``trial_error`` (1, 5): PyShoe's ARMSE-2D per detector (SHOE, ARED, AMVD, MBGTD, and the Vicon
labels) at that detector's best threshold for the trial. The ``zv_*`` labels are never used.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

PYSHOE_DETECTORS = ("shoe", "ared", "amvd", "mbgtd", "vicon")
ALIGN_DISTANCE_M = 0.8


@dataclass
class PyshoeTrial:
    name: str
    block: object  # SampleBlock
    truth_enu_m: np.ndarray  # (N, 3)
    pyshoe_error_m: np.ndarray  # (5,) per detector, PYSHOE_DETECTORS order


def pyshoe_dir() -> Path:
    from bench_orientation_broad import shared_data

    return shared_data() / "pyshoe"


def load_trial(path) -> PyshoeTrial:
    import scipy.io

    from imuscope.core.samples import SampleBlock

    mat = scipy.io.loadmat(path)
    imu = np.asarray(mat["imu"], float)
    block = SampleBlock.from_si(
        np.asarray(mat["ts"], float).ravel(), acc_mps2=imu[:, :3], gyro_radps=imu[:, 3:]
    )
    return PyshoeTrial(
        Path(path).stem,
        block,
        np.asarray(mat["gt"], float) * [1.0, -1.0, 1.0],
        np.asarray(mat["trial_error"], float).ravel(),
    )


def pyshoe_trials() -> list[PyshoeTrial]:
    return [load_trial(path) for path in sorted(pyshoe_dir().glob("*.mat"))]


def aligned_2d(est_m, truth_m) -> tuple[np.ndarray, np.ndarray]:
    """(estimate, truth) on the ground plane (N, 2), both from the origin, the estimate turned
    about up to match the truth at the first sample ALIGN_DISTANCE_M or more from the start."""
    est = np.asarray(est_m, float)[:, :2] - np.asarray(est_m, float)[0, :2]
    truth = np.asarray(truth_m, float)[:, :2] - np.asarray(truth_m, float)[0, :2]
    far = np.flatnonzero(np.linalg.norm(truth, axis=1) >= ALIGN_DISTANCE_M)
    at = int(far[0]) if len(far) else len(truth) - 1
    turn = np.arctan2(truth[at, 1], truth[at, 0]) - np.arctan2(est[at, 1], est[at, 0])
    c, s = np.cos(turn), np.sin(turn)
    return est @ np.array([[c, s], [-s, c]]), truth


def armse_2d(est_m, truth_m) -> float:
    """PyShoe's ARMSE-2D, m: the mean horizontal distance after :func:`aligned_2d`."""
    est, truth = aligned_2d(est_m, truth_m)
    return float(np.mean(np.linalg.norm(est - truth, axis=1)))
