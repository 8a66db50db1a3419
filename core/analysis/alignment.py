"""A reference in another frame, aligned to the estimate before scoring.

Motion capture gives the attitude of its *marker body* in *its own world* (EuRoC's Vicon room,
RepoIMU's), not the sensor's attitude in ENU. With the estimate ``R_est`` (sensor→ENU) and the
reference ``R_ref`` (marker→capture world), the two frames make

    R_est(t) ≈ A · R_ref(t) · B        A: capture world → ENU,  B: sensor → marker (both fixed)

:func:`fit_frames` finds A and B by least squares over the whole trial (alternating Procrustes
steps from several starting B, the reference also tried conjugated — a file giving world→body),
and :func:`align_attitude` applies them. Positions: the reference, turned by A's tilt when the
attitude was aligned, is turned about the vertical by the yaw that best fits the estimate's
horizontal path (a least-squares version of the PyShoe metric's turn), :func:`fit_yaw_deg`.

A fit on the estimate absorbs constant errors: it is used only when the reference is declared in
another frame (the readers say so in the header, ``reference_frame``), and reported with the score.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from imuscope.core.frames import quat_from_scipy_xyzw, quat_multiply, quat_scipy_xyzw

ITERATIONS = 40
SCOUT_ITERATIONS = 4  # per starting B; the best start is then iterated ITERATIONS times
MAX_FIT_SAMPLES = 2000  # evenly spread over the trial: plenty for three angles each of A and B


@dataclass(frozen=True)
class FrameAlignment:
    """world_quat: A (capture world → ENU), body_quat: B (sensor → marker), w first; conjugated:
    the reference was read as world→body; residual_deg: mean angle left between the two."""

    world_quat: np.ndarray
    body_quat: np.ndarray
    conjugated: bool
    residual_deg: float

    @property
    def world_angle_deg(self) -> float:
        return float(np.degrees(2 * np.arccos(min(1.0, abs(self.world_quat[0])))))

    @property
    def body_angle_deg(self) -> float:
        return float(np.degrees(2 * np.arccos(min(1.0, abs(self.body_quat[0])))))

    def as_dict(self) -> dict:
        return {
            "world_quat": [round(float(v), 6) for v in self.world_quat],
            "body_quat": [round(float(v), 6) for v in self.body_quat],
            "world_angle_deg": round(self.world_angle_deg, 3),
            "body_angle_deg": round(self.body_angle_deg, 3),
            "reference_conjugated": self.conjugated,
            "residual_deg": round(self.residual_deg, 3),
        }


def _polar(matrix: np.ndarray) -> np.ndarray:
    """The rotation nearest to ``matrix`` (3×3), by SVD."""
    u, _, vt = np.linalg.svd(matrix)
    d = np.sign(np.linalg.det(u @ vt)) or 1.0
    return u @ np.diag([1.0, 1.0, d]) @ vt


def _fit(est: np.ndarray, ref: np.ndarray, body: np.ndarray, iterations: int = ITERATIONS):
    """A, B from the starting B by alternating Procrustes steps; (A, B, mean residual °)."""
    for _ in range(iterations):
        world = _polar(np.einsum("nij,nkj->ik", est, ref @ body))  # Σ R_est (R_ref B)ᵀ
        body = _polar(np.einsum("nji,njk->ik", world @ ref, est))  # Σ (A R_ref)ᵀ R_est
    left = np.einsum("nji,njk->nik", world @ ref @ body, est)
    cos = np.clip((np.trace(left, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    return world, body, float(np.degrees(np.mean(np.arccos(cos))))


def fit_frames(q_est: np.ndarray, q_ref: np.ndarray, where=None) -> FrameAlignment | None:
    """A and B (see the module) from (N, 4) w-first attitudes, over the samples in ``where`` where
    both are known; None without at least 10 such samples."""
    q_est, q_ref = np.asarray(q_est, float), np.asarray(q_ref, float)
    both = np.isfinite(q_est).all(axis=1) & np.isfinite(q_ref).all(axis=1)
    if where is not None:
        both &= np.asarray(where, bool)
    index = np.flatnonzero(both)
    if len(index) < 10:
        return None
    index = index[:: max(1, len(index) // MAX_FIT_SAMPLES)]
    est = Rotation.from_quat(quat_scipy_xyzw(q_est[index])).as_matrix()
    best = None
    for conjugated in (False, True):
        ref_rot = Rotation.from_quat(quat_scipy_xyzw(q_ref[index]))
        ref = (ref_rot.inv() if conjugated else ref_rot).as_matrix()
        for start in Rotation.create_group("O"):  # the 24 turns of a cube: no local minimum is kept
            world, body, residual = _fit(est, ref, start.as_matrix(), SCOUT_ITERATIONS)
            if best is None or residual < best[3] - 1e-9:
                best = (body, ref, conjugated, residual)
    body, ref, conjugated, _ = best
    world, body, residual = _fit(est, ref, body)
    as_quat = lambda m: quat_from_scipy_xyzw(Rotation.from_matrix(m).as_quat()[None])[0]
    world_q, body_q = as_quat(world), as_quat(body)
    return FrameAlignment(
        world_q * np.sign(world_q[0] or 1.0),
        body_q * np.sign(body_q[0] or 1.0),
        conjugated,
        residual,
    )


def align_attitude(q_ref: np.ndarray, alignment: FrameAlignment) -> np.ndarray:
    """The reference as sensor→ENU: A ⊗ q_ref ⊗ B (q_ref conjugated first when the fit said so)."""
    q = np.asarray(q_ref, float)
    if alignment.conjugated:
        q = q * np.array([1.0, -1.0, -1.0, -1.0])
    n = len(q)
    return quat_multiply(
        quat_multiply(np.broadcast_to(alignment.world_quat, (n, 4)), q),
        np.broadcast_to(alignment.body_quat, (n, 4)),
    )


def fit_yaw_deg(pos_est_m: np.ndarray, pos_ref_m: np.ndarray) -> float:
    """The turn about the vertical (°, counter-clockwise) that best brings the reference's
    horizontal path, from its first known sample, onto the estimate's from the same sample."""
    est, ref = np.asarray(pos_est_m, float), np.asarray(pos_ref_m, float)
    both = np.flatnonzero(np.isfinite(est).all(axis=1) & np.isfinite(ref).all(axis=1))
    if len(both) < 2:
        return 0.0
    e = est[both, :2] - est[both[0], :2]
    r = ref[both, :2] - ref[both[0], :2]
    return float(
        np.degrees(
            np.arctan2(
                np.sum(r[:, 0] * e[:, 1] - r[:, 1] * e[:, 0]),
                np.sum(r[:, 0] * e[:, 0] + r[:, 1] * e[:, 1]),
            )
        )
    )


def align_position(
    pos_ref_m: np.ndarray, pos_est_m: np.ndarray, alignment: FrameAlignment | None = None
) -> tuple[np.ndarray, float]:
    """(the reference turned into the estimate's frame, the fitted yaw °): by A when the attitude
    was aligned, then about the vertical by :func:`fit_yaw_deg`."""
    ref = np.asarray(pos_ref_m, float)
    if alignment is not None:
        ref = Rotation.from_quat(quat_scipy_xyzw(alignment.world_quat[None])).apply(
            np.nan_to_num(ref)
        ) + np.where(np.isfinite(ref), 0.0, np.nan)
    yaw = fit_yaw_deg(pos_est_m, ref)
    return Rotation.from_euler("z", yaw, degrees=True).apply(np.nan_to_num(ref)) + np.where(
        np.isfinite(ref), 0.0, np.nan
    ), yaw
