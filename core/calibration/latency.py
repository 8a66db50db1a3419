"""Compass latency: how many samples the compass lags the accelerometer (and the gyro).

The report's method (seed-method.md, "Compass latency"): on a pure rotation (accelerometer on the
axis, so it reads gravity only), pair the attitude derived from the compass at time t with the
accelerometer sample k samples older, remove gravity, and find the k (0…40) that minimises the
residual linear acceleration.

Attitude from the compass with the accelerometer as the second vector (compass primary): it
matches the field direction exactly and turns about it to bring gravity as close as possible to
the accelerometer reading; the gravity it then predicts lies in the plane of the two readings at
the dip angle from the field. So the residual linear acceleration for lag k is, per sample,
``acc[t−k] − |g|·(cos δ·û + sin δ·ŵ)`` with û the compass direction, ŵ the unit part of the
accelerometer reading perpendicular to û, δ the dip (the median angle between the two at that
lag, the field and gravity being fixed in the world). Its RMS (m/s²) against k is the curve; the
minimum, refined by a parabola through its neighbours, is the latency.

Cross-check (fast): a world-fixed field seen in the sensor frame changes as ḃ = −ω × b. The lag
maximising the correlation between the compass's ḃ(t) and −ω(t−k) × b(t) (the gyro is in step
with the accelerometer) is the latency again.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.ndimage import uniform_filter1d

from imuscope.core.samples import GRAVITY_MPS2, SampleBlock

MAX_LAG_SAMPLES = 40
MIN_ROTATION_DPS = 20.0  # RMS rate below which a capture says nothing about the lag
MIN_CURVE_CONTRAST = 1.5  # worst/best residual ratio below which the minimum is not trustworthy


@dataclass
class LatencyResult:
    accepted: bool
    reason: str = ""
    latency_samples: float | None = None  # refined (fractional) lag
    latency_ms: float | None = None
    latency_samples_int: int | None = None
    sample_interval_ms: float | None = None
    residual_by_lag: list = field(default_factory=list)  # [[lag, residual m/s²], ...]
    crosscheck_samples: float | None = None
    crosscheck_ms: float | None = None
    correlation_by_lag: list = field(default_factory=list)

    def as_json(self) -> dict:
        return asdict(self)


def _parabolic(values: np.ndarray, i: int) -> float:
    if 0 < i < len(values) - 1:
        a, b, c = values[i - 1], values[i], values[i + 1]
        denom = a - 2 * b + c
        if denom != 0:
            return float(i + 0.5 * (a - c) / denom)
    return float(i)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def residual_for_lag(acc_g: np.ndarray, mag: np.ndarray, lag: int) -> float:
    """RMS residual linear acceleration (m/s²) pairing mag[t] with acc[t − lag]; NaN rows skipped."""
    if lag:
        acc, m = acc_g[:-lag], mag[lag:]
    else:
        acc, m = acc_g, mag
    ok = np.all(np.isfinite(acc), axis=1) & np.all(np.isfinite(m), axis=1)
    acc, m = acc[ok], m[ok]
    if len(acc) < 10:
        return float("nan")
    u = _unit(m)
    along = np.sum(acc * u, axis=1)
    perp = acc - along[:, None] * u
    w = _unit(perp)
    angle = np.arctan2(np.linalg.norm(perp, axis=1), along)  # between field and gravity reading
    dip = float(np.median(angle))
    g = float(np.median(np.linalg.norm(acc, axis=1)))
    predicted = g * (np.cos(dip) * u + np.sin(dip) * w)
    return float(np.sqrt(np.mean(np.sum((acc - predicted) ** 2, axis=1))) * GRAVITY_MPS2)


def crosscheck_correlation(
    time_s: np.ndarray, gyro_dps: np.ndarray, mag: np.ndarray, max_lag: int = MAX_LAG_SAMPLES
) -> np.ndarray:
    """Correlation of ḃ(t) with −ω(t−k) × b(t) for k = 0..max_lag, (max_lag+1,)."""
    t = np.asarray(time_s, dtype=float)
    m = np.asarray(mag, dtype=float).copy()
    for axis in range(3):  # fill compass dropouts so that the derivative exists
        good = np.isfinite(m[:, axis])
        m[:, axis] = np.interp(t, t[good], m[good, axis])
    w = np.radians(np.where(np.isfinite(gyro_dps), gyro_dps, 0.0))
    dt = float(np.median(np.diff(t)))
    k = max(1, int(round(0.02 / dt)))
    m = uniform_filter1d(m, k, axis=0)
    w = uniform_filter1d(w, k, axis=0)
    mdot = np.gradient(m, t, axis=0)
    out = np.full(max_lag + 1, np.nan)
    for lag in range(max_lag + 1):
        a = mdot[lag:]
        b = -np.cross(w[: len(w) - lag], m[lag:])
        out[lag] = np.sum(a * b) / np.sqrt(np.sum(a * a) * np.sum(b * b))
    return out


def estimate_latency(
    block: SampleBlock, correction="auto", max_lag: int = MAX_LAG_SAMPLES
) -> LatencyResult:
    """Compass delay from a pure-rotation capture.

    correction: a CompassCorrection applied to the compass first; "auto" fits one on the capture
    itself (rotations about three axes trace three great circles, enough for the fit; hard iron
    would otherwise make the field–gravity angle vary at every lag); None uses the readings as they are.
    """
    if not (block.has_sensor("acc") and block.has_sensor("mag")):
        return LatencyResult(False, "the capture needs accelerometer and compass readings")
    if len(block) < 4 * max_lag:
        return LatencyResult(False, f"capture too short ({len(block)} samples)")
    dt_ms = float(np.median(np.diff(block.time_s))) * 1000.0
    acc = np.where(block.acc_valid[:, None], block.acc_g, np.nan)
    mag = np.where(block.mag_valid[:, None], block.mag_gauss, np.nan)
    if isinstance(correction, str) and correction == "auto":
        from imuscope.core.calibration.compass_fit import fit_ellipsoid
        from imuscope.core.errors import CalibrationError

        try:
            correction = fit_ellipsoid(mag).correction
        except CalibrationError:
            correction = None
    if correction is not None:
        mag = correction.apply(mag)
    result = LatencyResult(False, sample_interval_ms=dt_ms)
    if block.has_sensor("gyro"):
        rate = np.sqrt(np.nanmean(np.sum(block.gyro_dps[block.gyro_valid] ** 2, axis=1)))
        if rate < MIN_ROTATION_DPS:
            result.reason = (
                f"the device hardly turned (RMS rate {rate:.1f} °/s < {MIN_ROTATION_DPS:g} °/s)"
            )
            return result
    residual = np.array([residual_for_lag(acc, mag, lag) for lag in range(max_lag + 1)])
    result.residual_by_lag = [[lag, float(r)] for lag, r in enumerate(residual)]
    if not np.any(np.isfinite(residual)):
        result.reason = "no pairs of accelerometer and compass readings"
        return result
    best = int(np.nanargmin(residual))
    result.latency_samples_int = best
    result.latency_samples = _parabolic(residual, best)
    result.latency_ms = result.latency_samples * dt_ms
    if block.has_sensor("gyro"):
        corr = crosscheck_correlation(
            block.time_s, np.where(block.gyro_valid[:, None], block.gyro_dps, np.nan), mag, max_lag
        )
        result.correlation_by_lag = [[lag, float(c)] for lag, c in enumerate(corr)]
        peak = int(np.nanargmax(corr))
        result.crosscheck_samples = _parabolic(-corr, peak)
        result.crosscheck_ms = result.crosscheck_samples * dt_ms
    contrast = float(np.nanmax(residual) / max(residual[best], 1e-12))
    if best == max_lag:
        result.reason = (
            f"the residual still falls at the largest lag tried ({max_lag}); no minimum found"
        )
    elif contrast < MIN_CURVE_CONTRAST:
        result.reason = (
            f"the residual hardly depends on the lag (worst/best {contrast:.2f}); rotate faster, "
            f"about horizontal axes"
        )
    elif (
        result.crosscheck_samples is not None
        and abs(result.crosscheck_samples - result.latency_samples) > 2.0
    ):
        result.reason = (
            f"the two methods disagree: residual minimum at {result.latency_samples:.1f} samples, "
            f"rate correlation at {result.crosscheck_samples:.1f} samples (is it a pure rotation?)"
        )
    else:
        result.accepted = True
    return result
