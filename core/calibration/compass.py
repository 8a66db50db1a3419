"""Compass calibration end to end: fit, quality, mixed-state and coverage checks, the verdict.

``calibrate_compass(block)`` is the batch path (CLI, a loaded log); the live one (the wizard) is
:class:`imuscope.core.calibration.compass_capture.CompassCapture`, which grades by the same rules
(:func:`grade`) and gives its verdict through :func:`evaluate`. Both return a
:class:`CompassResult` whose ``as_json()`` holds the keys of interfaces.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from imuscope.core.calibration.compass_correction import CompassCorrection
from imuscope.core.calibration.compass_coverage import (
    counts_of,
    coverage_directions,
    implausible_field_reason,
    jackknife_offset_sigma,
    regions_covered,
)
from imuscope.core.calibration.compass_fit import (
    MIN_POINTS,
    EllipsoidFit,
    fit_ellipsoid,
    fit_hard_iron,
)
from imuscope.core.calibration.compass_formats import (
    CALIBRATION_MODELS,
    all_forms,
    calibration_json,
)
from imuscope.core.calibration.compass_quality import (
    ACCEPT_LIMITS,
    CompassMetrics,
    compute_metrics,
    dip_spread_deg,
    gaps_pct,
)
from imuscope.core.calibration.compass_states import MixedStateReport, detect_mixed_states
from imuscope.core.errors import CalibrationError
from imuscope.core.samples import SampleBlock

MAX_FIT_POINTS = (
    6000  # a long log is thinned evenly in time before fitting (plenty for 10 parameters)
)

# The graded result (thresholds measured in benchmarks/bench_compass_coverage.py; docs/calibration.md):
FULL_MAX_GAPS_PCT = ACCEPT_LIMITS["gaps_pct"]  # hard + soft iron: MotionCal's gate (gaps < 15 %)
HARD_IRON_MAX_GAPS_PCT = (
    60.0  # an offset alone: gaps below this; beyond it the device barely rotated
)
HARD_IRON_MAX_SIGMA_GAUSS = 0.03  # ...and the offset's jackknife 1-σ (norm) under 3 µT
HARD_IRON_LIMITS = {
    k: ACCEPT_LIMITS[k] for k in ("variance_pct", "fit_error_pct")
}  # wobble: lopsided by nature
MODELS = CALIBRATION_MODELS  # the `model` key of the calibration JSON


@dataclass
class CompassResult:
    accepted: bool
    reasons: list = field(default_factory=list)
    correction: CompassCorrection | None = None
    fit: EllipsoidFit | None = None
    metrics: CompassMetrics | None = None
    mixed: MixedStateReport | None = None
    dip: dict = field(default_factory=dict)
    expected_field_gauss: float | None = None
    expected_field_source: str | None = None  # "entered" | world model name
    points_used: int = 0
    time_range_s: tuple | None = None
    model: str | None = (
        None  # "full" (hard + soft iron) | "hard-iron" (offset; soft iron kept) | None (refused)
    )
    soft_iron_source: str | None = None  # hard-iron: "profile" | "identity"
    offset_sigma_gauss: list | None = None  # 1-σ of the offset per axis (block jackknife), G
    notes: list = field(default_factory=list)  # why the result is not a full one, what to do for it
    fit_plausible: bool = False  # the fit's field strength can be the local field
    regions_covered: int = 0  # regions with ≥ 3 readings (green dots), of 100

    @property
    def reason(self) -> str:
        return "; ".join(self.reasons)

    def as_json(self, provenance: dict | None = None) -> dict:
        """interfaces.md's `calibrate compass` object, plus the other forms and provenance."""
        metrics = self.metrics.as_dict() if self.metrics else {k: None for k in ACCEPT_LIMITS}
        prov = {
            "points_used": self.points_used,
            "time_range_s": list(self.time_range_s) if self.time_range_s else None,
            "expected_field_gauss": self.expected_field_gauss,
            "expected_field_source": self.expected_field_source,
        }
        prov.update(provenance or {})
        extra = {
            "accepted": self.accepted,
            "model": self.model,
            "reason": self.reason,
            "reasons": list(self.reasons),
            "notes": list(self.notes),
            "stage": self.fit.stage if self.fit else None,
            "fitted_field_gauss": self.fit.fitted_field_gauss if self.fit else None,
            "fit_plausible": self.fit_plausible,
            "regions_covered": self.regions_covered,
            "offset_sigma_gauss": self.offset_sigma_gauss,
            "soft_iron_source": self.soft_iron_source,
            "outlier_fraction": self.fit.outlier_fraction if self.fit else None,
            "dip": self.dip,
            "mixed_states": self.mixed.as_dict() if self.mixed else None,
        }
        if self.correction is None or not self.fit_plausible:  # nothing here is a calibration
            out = {
                "offset_gauss": None,
                "matrix": None,
                "field_gauss": None,
                "phidget13": None,
                "metrics": metrics,
                "provenance": prov,
            }
            out.update(extra)
            return out
        try:
            return calibration_json(self.correction, metrics, prov, extra)
        except CalibrationError as exc:  # out of the vendor's ranges: still report the fit
            out = self.correction.as_dict()
            out.update({"phidget13": None, "metrics": metrics, "provenance": prov})
            out.update(extra)
            out["accepted"] = False
            out["model"] = None
            out["reasons"] = unique_in_order([*self.reasons, str(exc)])
            out["reason"] = "; ".join(out["reasons"])
            return out


def unique_in_order(texts) -> list:
    """Each text once, in order."""
    return list(dict.fromkeys(texts))


def thinned_index(n: int, limit: int) -> np.ndarray:
    """Indices of at most ``limit`` of ``n`` readings, spread evenly (all of them when n ≤ limit)."""
    return np.arange(n) if n <= limit else np.linspace(0, n - 1, limit).astype(int)


def coverage_reason(gaps: float) -> str | None:
    """What the coverage allows, as a refusal reason (None when it allows at least an offset)."""
    if gaps >= HARD_IRON_MAX_GAPS_PCT:
        return (
            f"coverage: the device barely rotated (gaps {gaps:.0f} % of the sphere, an offset needs "
            f"< {HARD_IRON_MAX_GAPS_PCT:g} %; turn it through every orientation)"
        )
    return None


def soft_iron_note(gaps: float) -> str:
    return (
        f"soft iron not fitted: gaps {gaps:.1f} % ≥ {FULL_MAX_GAPS_PCT:g} % (turn the device through the "
        f"orientations not yet covered for a full calibration)"
    )


def grade(
    gaps: float,
    metrics: CompassMetrics,
    hard_metrics: CompassMetrics | None = None,
    offset_sigma_norm_gauss: float | None = None,
    stage: str = "full",
) -> tuple[str | None, list, list]:
    """(model or None, refusal reasons, notes) from coverage (gaps %, on plausible directions),
    the full fit's metrics and, when there, the hard-iron fit's metrics and offset σ."""
    others = [f for f in metrics.failures() if not f.startswith("gaps")]
    if gaps < FULL_MAX_GAPS_PCT and stage != "offset":
        # the sphere is covered: a fit that still does not describe it is refused, not downgraded
        return (None, others, []) if others else ("full", [], [])
    refused = coverage_reason(gaps)
    if refused:
        return None, [refused], []
    notes = [
        soft_iron_note(gaps)
        if gaps >= FULL_MAX_GAPS_PCT
        else "soft iron not fitted: too few readings"
    ]
    if hard_metrics is None:
        return None, ["no hard-iron fit"], []
    reasons = hard_metrics.failures(HARD_IRON_LIMITS)
    if (
        offset_sigma_norm_gauss is not None
        and not offset_sigma_norm_gauss <= HARD_IRON_MAX_SIGMA_GAUSS
    ):
        reasons.append(
            f"offset uncertain: ± {offset_sigma_norm_gauss * 100:.1f} µT ≥ "
            f"{HARD_IRON_MAX_SIGMA_GAUSS * 100:g} µT (turn about more axes)"
        )
    if reasons:
        return None, reasons, []
    return "hard-iron", [], notes


def evaluate(
    mag_gauss: np.ndarray,
    acc_g: np.ndarray | None = None,
    time_s: np.ndarray | None = None,
    gyro_dps: np.ndarray | None = None,
    expected_field_gauss: float | None = None,
    expected_field_source: str | None = None,
    stage: str = "auto",
    check_mixed: bool = True,
    soft_iron: np.ndarray | None = None,
    fallback_offset_gauss: np.ndarray | None = None,
) -> CompassResult:
    """Fit, measure and grade raw readings mag_gauss (N, 3) (NaN rows = no reading).

    acc_g (N, 3) gives the dip spread; time_s (N,) and gyro_dps (N, 3) the mixed-state check.
    soft_iron (3, 3): the profile's matrix, kept by a hard-iron result (None: identity);
    fallback_offset_gauss (3,): the profile's offset, for the directions of readings when the fit is
    implausible. The result is ``full``, ``hard-iron`` or refused (``model`` None).
    """
    mag = np.asarray(mag_gauss, dtype=float).reshape(-1, 3)
    valid = np.all(np.isfinite(mag), axis=1)
    result = CompassResult(
        False,
        expected_field_gauss=expected_field_gauss,
        expected_field_source=expected_field_source,
        points_used=int(np.count_nonzero(valid)),
    )
    if time_s is not None and len(time_s):
        result.time_range_s = (float(np.nanmin(time_s)), float(np.nanmax(time_s)))
    if result.points_used < MIN_POINTS["offset"]:
        result.reasons.append(
            f"only {result.points_used} compass readings; at least {MIN_POINTS['offset']} needed"
        )
        return result
    index = np.flatnonzero(valid)[thinned_index(result.points_used, MAX_FIT_POINTS)]
    try:
        fit = fit_ellipsoid(mag[index], stage=stage, expected_field_gauss=expected_field_gauss)
    except CalibrationError as exc:
        result.reasons.append(str(exc))
        return result
    result.fit, result.correction = fit, fit.correction
    implausible = implausible_field_reason(fit.fitted_field_gauss, expected_field_gauss)
    result.fit_plausible = implausible is None
    counts = counts_of(
        coverage_directions(
            mag[index], fit.correction if result.fit_plausible else None, fallback_offset_gauss
        )
    )
    result.regions_covered = regions_covered(counts)
    gaps = gaps_pct(counts)
    if implausible:  # nothing but the coverage means anything: no metrics, no dip
        result.metrics = CompassMetrics(gaps, float("nan"), float("nan"), float("nan"))
        result.reasons = unique_in_order([r for r in (coverage_reason(gaps), implausible) if r])
        return result
    corrected = fit.correction.apply(mag[index][fit.inliers])
    result.metrics = metrics = compute_metrics(corrected, fit.correction.field_gauss)
    metrics.gaps_pct = gaps
    reasons = []
    if check_mixed and time_s is not None:
        # In the corrected space when the fit describes the data, else raw (a compromise fit
        # of two states distorts the space and would blur them).
        good_fit = (
            metrics.fit_error_pct < ACCEPT_LIMITS["fit_error_pct"]
            and metrics.variance_pct < ACCEPT_LIMITS["variance_pct"]
        )
        space = fit.correction.apply(mag) if good_fit else mag
        result.mixed = detect_mixed_states(
            np.asarray(time_s, dtype=float), space, gyro_dps, fit.correction.field_gauss
        )
        if result.mixed.mixed:
            reasons.append(result.mixed.reason())
    hard_fit = hard_metrics = sigma = None
    if gaps >= FULL_MAX_GAPS_PCT or fit.stage == "offset" or metrics.failures():
        try:
            hard_fit = fit_hard_iron(mag[index], soft_iron, expected_field_gauss)
        except CalibrationError as exc:
            reasons.append(str(exc))
        else:
            hard_metrics = compute_metrics(
                hard_fit.correction.apply(mag[index][hard_fit.inliers]),
                hard_fit.correction.field_gauss,
            )
            sigma = jackknife_offset_sigma(mag[index][hard_fit.inliers], hard_fit.correction.matrix)
    model, grade_reasons, notes = grade(
        gaps,
        metrics,
        hard_metrics,
        None if sigma is None else float(np.linalg.norm(sigma)),
        fit.stage,
    )
    reasons += grade_reasons
    if model == "hard-iron":
        result.fit, result.correction = hard_fit, hard_fit.correction
        result.soft_iron_source = "identity" if soft_iron is None else "profile"
        result.offset_sigma_gauss = sigma.tolist()
        corrected = hard_fit.correction.apply(mag[index][hard_fit.inliers])
        metrics.variance_pct, metrics.fit_error_pct = (
            hard_metrics.variance_pct,
            hard_metrics.fit_error_pct,
        )
        metrics.wobble_pct = hard_metrics.wobble_pct
    elif model == "full":
        result.offset_sigma_gauss = jackknife_offset_sigma(
            mag[index][fit.inliers], fit.correction.matrix
        ).tolist()
    if acc_g is not None:
        used = result.fit.inliers
        acc = np.asarray(acc_g, dtype=float).reshape(-1, 3)[index][used]
        result.dip = dip_spread_deg(result.correction.apply(mag[index][used]), acc)
    try:
        all_forms(result.correction)  # validates invertibility and the vendor's ranges
    except CalibrationError as exc:
        reasons.append(str(exc))
    result.reasons = unique_in_order(reasons)
    result.notes = notes
    result.accepted = not result.reasons and model is not None
    result.model = model if result.accepted else None
    return result


def calibrate_compass(
    block: SampleBlock,
    expected_field_gauss: float | None = None,
    latitude_deg: float | None = None,
    longitude_deg: float | None = None,
    stage: str = "auto",
    profile_correction: CompassCorrection | None = None,
) -> CompassResult:
    """Batch calibration from a log's block (compass, accelerometer, gyro, time).

    profile_correction: the device's calibration so far (its profile's), whose soft iron a
    hard-iron result keeps and whose offset gives directions when the fit is implausible."""
    source = None
    if expected_field_gauss is not None:
        source = "entered"
    elif latitude_deg is not None and longitude_deg is not None:
        from imuscope.core.calibration.world_field import MODEL_NAME, total_field_gauss

        expected_field_gauss = total_field_gauss(latitude_deg, longitude_deg)
        source = f"{MODEL_NAME} at {latitude_deg:.3f}°, {longitude_deg:.3f}°"
    mag = np.where(block.mag_valid[:, None], block.mag_gauss, np.nan)
    acc = (
        np.where(block.acc_valid[:, None], block.acc_g, np.nan) if block.has_sensor("acc") else None
    )
    gyro = (
        np.where(block.gyro_valid[:, None], block.gyro_dps, np.nan)
        if block.has_sensor("gyro")
        else None
    )
    return evaluate(
        mag,
        acc,
        block.time_s,
        gyro,
        expected_field_gauss,
        source,
        stage,
        soft_iron=None if profile_correction is None else profile_correction.matrix,
        fallback_offset_gauss=None
        if profile_correction is None
        else profile_correction.offset_gauss,
    )
