"""Robust ellipsoid fit of raw compass readings: hard-iron offset and symmetric soft-iron matrix.

Model: the raw field m (gauss) of a constant local field b seen through hard and soft iron is
``m = S·b + h``; its readings lie on an ellipsoid. We fit the unit-sphere map
``u = W·(m − c)`` (W symmetric positive definite, c the offset) minimising the geometric-ish
radial residual ``|u| − 1`` with a robust (soft-L1) loss, then trim gross outliers and refit.

Stages, as MotionCal (but chosen by how much of the sphere is covered, not only by count):
- ``offset``: W = I/R — hard iron and field strength only (4 parameters);
- ``diag``:   W diagonal — plus per-axis gains (6);
- ``full``:   W symmetric — the full soft-iron matrix (9).

The fitted field strength is the radius of the sphere of equal volume, det(W)^(−1/3); with an
expected local field given, the correction is scaled to it instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from imuscope.core.calibration.compass_correction import CompassCorrection
from imuscope.core.calibration.compass_quality import gaps_pct, region_counts
from imuscope.core.errors import CalibrationError

STAGES = ("offset", "diag", "full")
MIN_POINTS = {"offset": 40, "diag": 100, "full": 150}  # MotionCal's thresholds
# Coverage (gaps %, on the sphere-fit directions) needed before fitting more parameters: a
# partly covered sphere pins the centre but not the axis gains.
MAX_GAPS_FOR = {"diag": 45.0, "full": 25.0}
ROBUST_SCALE = (
    0.01  # soft-L1 knee: radial residual (1 % of the radius) above which points count less
)
TRIM_SIGMAS = 5.0  # after the robust fit, drop points beyond this many robust σ (MAD)
MAX_EVALUATIONS = 100  # a well-posed fit converges in ~10; a patch of readings would wander off
TRIM_FLOOR = 0.02  # ...but never trim points within 2 % of the radius


@dataclass
class EllipsoidFit:
    """A fitted correction plus what the fit saw."""

    correction: CompassCorrection  # scaled to field_gauss (expected field if given, else fitted)
    fitted_field_gauss: float  # det(W)^(−1/3): the field strength the data alone imply, G
    stage: str  # offset | diag | full
    inliers: np.ndarray  # (N,) bool: readings kept after trimming
    residual_rms_rel: float  # RMS of |u| − 1 on inliers (relative radial error)
    n_points: int

    @property
    def outlier_fraction(self) -> float:
        return 1.0 - float(np.count_nonzero(self.inliers)) / self.n_points if self.n_points else 0.0


def sphere_fit(mag_gauss: np.ndarray) -> tuple[np.ndarray, float]:
    """Linear least-squares sphere: |m|² = 2 m·c + k, R² = k + |c|². Returns (centre (3,), R)."""
    m = np.asarray(mag_gauss, dtype=float)
    design = np.column_stack([2.0 * m, np.ones(len(m))])
    solution, *_ = np.linalg.lstsq(design, np.sum(m**2, axis=1), rcond=None)
    centre, k = solution[:3], solution[3]
    radius_sq = k + centre @ centre
    if not radius_sq > 0:
        raise CalibrationError("sphere fit failed: the readings do not enclose a centre")
    return centre, float(np.sqrt(radius_sq))


_UPPER = np.triu_indices(3)


def _unpack(params: np.ndarray, stage: str) -> tuple[np.ndarray, np.ndarray]:
    centre = params[:3]
    if stage == "offset":
        w = np.eye(3) * params[3]
    elif stage == "diag":
        w = np.diag(params[3:6])
    else:
        w = np.zeros((3, 3))
        w[_UPPER] = params[3:9]
        w = w + w.T - np.diag(np.diag(w))
    return centre, w


def _pack(centre: np.ndarray, w: np.ndarray, stage: str) -> np.ndarray:
    if stage == "offset":
        return np.concatenate([centre, [np.cbrt(np.linalg.det(w))]])
    if stage == "diag":
        return np.concatenate([centre, np.diag(w)])
    return np.concatenate([centre, w[_UPPER]])


def _residuals(params: np.ndarray, m: np.ndarray, stage: str) -> np.ndarray:
    """Radial residual in gauss: (|W(m − c)| − 1)·R with R = det(W)^(−1/3).

    In absolute units, not relative ones: a relative residual would reward a huge sphere through
    a small patch of readings (the residual shrinks with the radius).
    """
    centre, w = _unpack(params, stage)
    det = np.linalg.det(w)
    radius = np.cbrt(1.0 / det) if det > 0 else 1e6
    return (np.linalg.norm((m - centre) @ w.T, axis=1) - 1.0) * radius


def _solve(m: np.ndarray, start: np.ndarray, stage: str, robust: bool, radius: float) -> np.ndarray:
    result = least_squares(
        _residuals,
        start,
        args=(m, stage),
        method="trf",
        loss="soft_l1" if robust else "linear",
        f_scale=ROBUST_SCALE * radius,
        x_scale="jac",
        max_nfev=MAX_EVALUATIONS,
    )
    return result.x


def choose_stage(n_points: int, coverage_gaps_pct: float) -> str:
    """The richest model the amount and spread of the data support."""
    if n_points >= MIN_POINTS["full"] and coverage_gaps_pct <= MAX_GAPS_FOR["full"]:
        return "full"
    if n_points >= MIN_POINTS["diag"] and coverage_gaps_pct <= MAX_GAPS_FOR["diag"]:
        return "diag"
    return "offset"


def fit_ellipsoid(
    mag_gauss: np.ndarray,
    stage: str = "auto",
    expected_field_gauss: float | None = None,
    robust: bool = True,
) -> EllipsoidFit:
    """Fit the correction to raw readings (N, 3) gauss; NaN rows are ignored.

    stage: 'auto' (by count and coverage), 'offset', 'diag' or 'full'. Raises CalibrationError
    with the reason when there are too few readings or the result is not an ellipsoid.
    """
    m_all = np.asarray(mag_gauss, dtype=float).reshape(-1, 3)
    finite = np.all(np.isfinite(m_all), axis=1)
    m = m_all[finite]
    if len(m) < MIN_POINTS["offset"]:
        raise CalibrationError(
            f"only {len(m)} compass readings; at least {MIN_POINTS['offset']} are needed"
        )
    centre, radius = sphere_fit(m)
    if stage == "auto":
        stage = choose_stage(len(m), gaps_pct(region_counts(m - centre)))
    elif stage not in STAGES:
        raise ValueError(f"stage must be 'auto' or one of {STAGES}, not {stage!r}")
    elif len(m) < MIN_POINTS[stage]:
        raise CalibrationError(
            f"{stage} fit needs at least {MIN_POINTS[stage]} readings, got {len(m)}"
        )

    # Robust staged solve: each stage starts from the previous one's answer.
    params = np.concatenate([centre, [1.0 / radius]])
    w = np.eye(3) / radius
    inliers = np.ones(len(m), dtype=bool)
    for current in STAGES[: STAGES.index(stage) + 1]:
        params = _solve(m, _pack(centre, w, current), current, robust, radius)
        centre, w = _unpack(params, current)
    if robust:
        residual = _residuals(params, m, stage) / radius
        mad_sigma = 1.4826 * np.median(np.abs(residual - np.median(residual)))
        inliers = np.abs(residual) <= max(TRIM_SIGMAS * mad_sigma, TRIM_FLOOR)
        if np.count_nonzero(inliers) >= MIN_POINTS["offset"] and not np.all(inliers):
            params = _solve(m[inliers], params, stage, robust, radius)
            centre, w = _unpack(params, stage)

    eigenvalues = np.linalg.eigvalsh(w)
    if not np.all(eigenvalues > 0):
        raise CalibrationError(
            "the readings do not lie on an ellipsoid (fitted matrix not positive definite)"
        )
    fitted_field = float(np.linalg.det(w) ** (-1.0 / 3.0))
    field_gauss = fitted_field if expected_field_gauss is None else float(expected_field_gauss)
    residual = _residuals(params, m[inliers], stage) / fitted_field
    full_inliers = np.zeros(len(m_all), dtype=bool)
    full_inliers[np.flatnonzero(finite)[inliers]] = True
    return EllipsoidFit(
        correction=CompassCorrection(centre, w * field_gauss, field_gauss),
        fitted_field_gauss=fitted_field,
        stage=stage,
        inliers=full_inliers,
        residual_rms_rel=float(np.sqrt(np.mean(residual**2))),
        n_points=int(len(m)),
    )


def fit_hard_iron(
    mag_gauss: np.ndarray,
    soft_iron: np.ndarray | None = None,
    expected_field_gauss: float | None = None,
    robust: bool = True,
) -> EllipsoidFit:
    """Hard-iron offset only, through a soft-iron matrix kept as it is (a profile's; None: identity).

    The readings (N, 3) gauss are mapped through the matrix's shape (the matrix scaled to unit
    determinant) and a sphere is fitted there: what a capture that covers too little for a soft-iron
    fit still pins down. The correction keeps that shape, scaled so that |b| is the expected field
    (or the fitted one).
    """
    shape = np.eye(3) if soft_iron is None else np.asarray(soft_iron, dtype=float).reshape(3, 3)
    det = float(np.linalg.det(shape))
    if not det > 0:
        raise CalibrationError(
            f"the soft-iron matrix kept for a hard-iron fit is not usable (det = {det:.3g})"
        )
    shape = shape / np.cbrt(det)
    mag = np.asarray(mag_gauss, dtype=float).reshape(-1, 3)
    sphere = fit_ellipsoid(mag @ shape.T, stage="offset", robust=robust)
    radius = sphere.fitted_field_gauss
    field_gauss = radius if expected_field_gauss is None else float(expected_field_gauss)
    offset = np.linalg.solve(shape, sphere.correction.offset_gauss)
    return EllipsoidFit(
        correction=CompassCorrection(offset, shape * (field_gauss / radius), field_gauss),
        fitted_field_gauss=radius,
        stage="offset",
        inliers=sphere.inliers,
        residual_rms_rel=sphere.residual_rms_rel,
        n_points=sphere.n_points,
    )
