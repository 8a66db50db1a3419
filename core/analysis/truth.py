"""Errors against a ground truth (the simulator's, BROAD's optical reference), per sample.

Attitude errors follow the BROAD benchmark's definitions (``../shared/data/README.md``): the error
quaternion in the global frame ``e = q_est ⊗ q_ref⁻¹``; total ``2·acos|e_w|``, heading
``2·atan(|e_z / e_w|)``, inclination ``2·acos(√(e_w² + e_z²))``. Scores are RMSEs over the samples
where the reference is known (and, when the log says so, the board moves).

A reference position has its own origin (motion capture's), the estimate starts at 0: the
reference is moved to start where the estimate starts, at the first sample both have.
"""

from __future__ import annotations

import numpy as np

from imuscope.core.frames import quat_conjugate, quat_multiply


def has_reference_attitude(block) -> bool:
    """Whether a SampleBlock carries a reference attitude for at least one sample."""
    return block.true_quat is not None and bool(np.isfinite(block.true_quat).all(axis=1).any())


def has_reference_position(block) -> bool:
    """Whether a SampleBlock carries a reference position for at least one sample."""
    return block.true_pos_m is not None and bool(np.isfinite(block.true_pos_m).all(axis=1).any())


def reference_names(block) -> list[str]:
    """What reference a SampleBlock carries: ["attitude", "position"], either, or []."""
    return [
        name
        for name, present in (
            ("attitude", has_reference_attitude(block)),
            ("position", has_reference_position(block)),
        )
        if present
    ]


def attitude_errors_deg(q_est: np.ndarray, q_ref: np.ndarray) -> dict[str, np.ndarray]:
    """(N,) total, heading and inclination errors in degrees; NaN where either is unknown."""
    e = quat_multiply(
        np.asarray(q_est, dtype=float), quat_conjugate(np.asarray(q_ref, dtype=float))
    )
    ew, ez = e[:, 0], e[:, 3]
    with np.errstate(invalid="ignore", divide="ignore"):
        total = 2.0 * np.arccos(np.clip(np.abs(ew), 0.0, 1.0))
        heading = 2.0 * np.arctan(np.abs(ez / ew))
        inclination = 2.0 * np.arccos(np.clip(np.sqrt(ew * ew + ez * ez), 0.0, 1.0))
    return {
        "total": np.rad2deg(total),
        "heading": np.rad2deg(heading),
        "inclination": np.rad2deg(inclination),
    }


def rmse(values: np.ndarray, where: np.ndarray | None = None) -> float:
    """Root mean square of the finite ``values`` (within ``where``); NaN if none."""
    values = np.asarray(values, dtype=float)
    keep = (
        np.isfinite(values)
        if where is None
        else np.isfinite(values) & np.asarray(where, dtype=bool)
    )
    return float(np.sqrt(np.mean(values[keep] ** 2))) if keep.any() else float("nan")


def aligned_reference_position(pos_ref_m: np.ndarray, pos_est_m: np.ndarray) -> np.ndarray:
    """``pos_ref_m`` (N, 3) moved so it starts where ``pos_est_m`` does (first sample with both);
    all NaN when they never overlap."""
    pos_ref_m = np.asarray(pos_ref_m, dtype=float)
    pos_est_m = np.asarray(pos_est_m, dtype=float)
    both = np.flatnonzero(
        np.all(np.isfinite(pos_ref_m), axis=1) & np.all(np.isfinite(pos_est_m), axis=1)
    )
    if not len(both):
        return np.full_like(pos_ref_m, np.nan)
    return pos_ref_m - pos_ref_m[both[0]] + pos_est_m[both[0]]


def truth_scores(q_est, q_ref, pos_est_m, pos_ref_m, moving=None) -> dict[str, float]:
    """RMSE of each attitude error (degrees, over ``moving`` samples when given, as BROAD scores)
    and the position error (metres) of the aligned reference: its RMSE and its value at the end."""
    errors = attitude_errors_deg(q_est, q_ref)
    scores = {f"{name}_rmse_deg": rmse(values, moving) for name, values in errors.items()}
    distance = np.linalg.norm(
        np.asarray(pos_est_m, dtype=float) - aligned_reference_position(pos_ref_m, pos_est_m),
        axis=1,
    )
    known = np.flatnonzero(np.isfinite(distance))
    scores["position_rmse_m"] = rmse(distance)
    scores["position_final_m"] = float(distance[known[-1]]) if len(known) else float("nan")
    return scores
