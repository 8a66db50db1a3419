"""Compass capture quality: MotionCal's 100 equal-area regions, gaps, variance, wobble, fit error,
the "good enough" gate with hysteresis, and the spread of the dip angle between gravity and field.

Every metric is in percent and is computed on **corrected** field readings (gauss, (N, 3)), i.e.
after the current fit ``b = matrix · (m − offset_gauss)``. Definitions: ../shared/spec/compass-quality.md.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

N_REGIONS = 100
CAP_LAT_DEG = 78.52  # |lat| above this: one polar cap region
TROPIC_LAT_DEG = 42.84  # |lat| up to this: the 34-region tropical bands
TEMPERATE_REGIONS = 15
TROPICAL_REGIONS = 34
CENTRE_LAT_DEG = {"cap": 90.0, "temperate": 60.68, "tropical": 21.42}

# Gate (MotionCal): accept below all four, then withdraw only above the looser limits.
ACCEPT_LIMITS = {"gaps_pct": 15.0, "variance_pct": 4.5, "wobble_pct": 4.0, "fit_error_pct": 5.0}
WITHDRAW_LIMITS = {"gaps_pct": 20.0, "variance_pct": 5.0, "wobble_pct": 5.0, "fit_error_pct": 6.0}
EARTH_FIELD_RANGE_GAUSS = (0.22, 0.67)  # a fitted field outside this is not the Earth's field


def _lat_lon_deg(directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d = np.asarray(directions, dtype=float)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    lat = np.degrees(np.arcsin(np.clip(d[..., 2], -1.0, 1.0)))
    lon = np.degrees(np.arctan2(d[..., 1], d[..., 0])) + 180.0  # 0..360
    return lat, lon


def region_index(vectors: np.ndarray) -> np.ndarray:
    """Region 0..99 of each field direction (N, 3), any length but zero.

    0 north cap; 1..15 north temperate; 16..49 north tropical (lat ≥ 0); 50..83 south tropical;
    84..98 south temperate; 99 south cap. Longitude cells are counted from lon = 0 (−x axis).
    """
    lat, lon = _lat_lon_deg(vectors)
    lon = np.mod(lon, 360.0)
    temperate_cell = np.minimum(
        (lon / (360.0 / TEMPERATE_REGIONS)).astype(int), TEMPERATE_REGIONS - 1
    )
    tropical_cell = np.minimum((lon / (360.0 / TROPICAL_REGIONS)).astype(int), TROPICAL_REGIONS - 1)
    region = np.empty(lat.shape, dtype=int)
    region[lat > CAP_LAT_DEG] = 0
    band = (lat > TROPIC_LAT_DEG) & (lat <= CAP_LAT_DEG)
    region[band] = 1 + temperate_cell[band]
    band = (lat >= 0.0) & (lat <= TROPIC_LAT_DEG)
    region[band] = 16 + tropical_cell[band]
    band = (lat < 0.0) & (lat >= -TROPIC_LAT_DEG)
    region[band] = 50 + tropical_cell[band]
    band = (lat < -TROPIC_LAT_DEG) & (lat >= -CAP_LAT_DEG)
    region[band] = 84 + temperate_cell[band]
    region[lat < -CAP_LAT_DEG] = 99
    return region


def _unit_from_lat_lon(lat_deg: float, lon_deg: float) -> np.ndarray:
    lat, lon = np.radians(lat_deg), np.radians(lon_deg - 180.0)
    return np.array([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)])


def _region_centres() -> np.ndarray:
    centres = [_unit_from_lat_lon(90.0, 180.0)]
    for n, lat in (
        (TEMPERATE_REGIONS, CENTRE_LAT_DEG["temperate"]),
        (TROPICAL_REGIONS, CENTRE_LAT_DEG["tropical"]),
        (TROPICAL_REGIONS, -CENTRE_LAT_DEG["tropical"]),
        (TEMPERATE_REGIONS, -CENTRE_LAT_DEG["temperate"]),
    ):
        centres += [_unit_from_lat_lon(lat, (i + 0.5) * 360.0 / n) for i in range(n)]
    centres.append(_unit_from_lat_lon(-90.0, 180.0))
    return np.array(centres)


REGION_CENTRES = _region_centres()
"""(100, 3) unit vectors: each region's ideal centre (middle longitude, the band's centre latitude)."""


def region_counts(corrected_gauss: np.ndarray) -> np.ndarray:
    """Readings per region, (100,) ints."""
    if len(corrected_gauss) == 0:
        return np.zeros(N_REGIONS, dtype=int)
    return np.bincount(region_index(corrected_gauss), minlength=N_REGIONS)


def gaps_pct(counts: np.ndarray) -> float:
    """MotionCal's gaps: 1 per empty region, 0.2 for one reading, 0.01 for two, 0 for ≥ 3."""
    counts = np.asarray(counts)
    return float(
        np.sum(
            np.where(counts == 0, 1.0, np.where(counts == 1, 0.2, np.where(counts == 2, 0.01, 0.0)))
        )
    )


def variance_pct(corrected_gauss: np.ndarray) -> float:
    """Standard deviation of |B| over mean |B|, percent."""
    norms = np.linalg.norm(corrected_gauss, axis=1)
    return float(np.std(norms) / np.mean(norms) * 100.0) if len(norms) else 100.0


def wobble_pct(corrected_gauss: np.ndarray) -> float:
    """Length of the mean (region mean − ideal centre·mean|B|) over occupied regions, ÷ mean|B|, %."""
    if len(corrected_gauss) == 0:
        return 100.0
    mean_norm = float(np.mean(np.linalg.norm(corrected_gauss, axis=1)))
    regions = region_index(corrected_gauss)
    counts = np.bincount(regions, minlength=N_REGIONS)
    sums = np.zeros((N_REGIONS, 3))
    np.add.at(sums, regions, corrected_gauss)
    occupied = counts > 0
    offsets = sums[occupied] / counts[occupied, None] - REGION_CENTRES[occupied] * mean_norm
    return float(np.linalg.norm(offsets.mean(axis=0)) / mean_norm * 100.0)


def fit_error_pct(corrected_gauss: np.ndarray, field_gauss: float) -> float:
    """√mean(r²) / (2B²) × 100 with the algebraic residual r = |b|² − B²."""
    if len(corrected_gauss) == 0:
        return 100.0
    r = np.sum(corrected_gauss**2, axis=1) - field_gauss**2
    return float(np.sqrt(np.mean(r**2)) / (2.0 * field_gauss**2) * 100.0)


@dataclass
class CompassMetrics:
    """The four MotionCal metrics, percent."""

    gaps_pct: float
    variance_pct: float
    wobble_pct: float
    fit_error_pct: float

    def as_dict(self) -> dict:
        return {k: float(v) for k, v in asdict(self).items()}

    def passes(self, limits: dict = ACCEPT_LIMITS) -> bool:
        return all(getattr(self, name) < limit for name, limit in limits.items())

    def failures(self, limits: dict = ACCEPT_LIMITS) -> list[str]:
        """Human-readable reasons for each metric at or over its limit."""
        return [
            f"{name.replace('_pct', '').replace('_', ' ')} {getattr(self, name):.1f} % ≥ {limit:g} %"
            for name, limit in limits.items()
            if not getattr(self, name) < limit
        ]


def compute_metrics(corrected_gauss: np.ndarray, field_gauss: float) -> CompassMetrics:
    """All four metrics of corrected readings (N, 3) gauss, for a fit of field strength field_gauss."""
    corrected_gauss = np.asarray(corrected_gauss, dtype=float).reshape(-1, 3)
    return CompassMetrics(
        gaps_pct=gaps_pct(region_counts(corrected_gauss)),
        variance_pct=variance_pct(corrected_gauss),
        wobble_pct=wobble_pct(corrected_gauss),
        fit_error_pct=fit_error_pct(corrected_gauss, field_gauss),
    )


class QualityGate:
    """MotionCal's accept/withdraw gate with hysteresis, so a live indicator does not flicker."""

    def __init__(self, accept: dict = ACCEPT_LIMITS, withdraw: dict = WITHDRAW_LIMITS):
        self.accept_limits = dict(accept)
        self.withdraw_limits = dict(withdraw)
        self.accepted = False

    def update(self, metrics: CompassMetrics) -> bool:
        if self.accepted:
            self.accepted = all(getattr(metrics, k) <= v for k, v in self.withdraw_limits.items())
        else:
            self.accepted = metrics.passes(self.accept_limits)
        return self.accepted

    def reset(self) -> None:
        self.accepted = False


def dip_angles_deg(corrected_gauss: np.ndarray, acc_g: np.ndarray) -> np.ndarray:
    """Angle between the field and the downward gravity direction, degrees, (N,).

    With the accelerometer reading +1 g up at rest, "down" is −acc. The magnetic dip (inclination)
    is 90° minus this angle; a good calibration keeps it constant whatever the attitude.
    """
    b = np.asarray(corrected_gauss, dtype=float)
    down = -np.asarray(acc_g, dtype=float)
    cos = np.sum(b * down, axis=1) / (np.linalg.norm(b, axis=1) * np.linalg.norm(down, axis=1))
    return 90.0 - np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def dip_spread_deg(
    corrected_gauss: np.ndarray, acc_g: np.ndarray, max_acc_dev_g: float = 0.05
) -> dict:
    """Mean and standard deviation of the dip angle (°) over readings taken near rest.

    Only readings whose accelerometer norm is within max_acc_dev_g of 1 g are used (otherwise
    the accelerometer is not measuring gravity). Returns {"dip_mean_deg", "dip_std_deg", "n"}.
    """
    acc = np.asarray(acc_g, dtype=float)
    good = np.all(np.isfinite(acc), axis=1) & np.all(np.isfinite(corrected_gauss), axis=1)
    good &= (
        np.abs(np.linalg.norm(np.where(np.isfinite(acc), acc, 0.0), axis=1) - 1.0) < max_acc_dev_g
    )
    if np.count_nonzero(good) < 3:
        return {"dip_mean_deg": None, "dip_std_deg": None, "n": int(np.count_nonzero(good))}
    dips = dip_angles_deg(np.asarray(corrected_gauss)[good], acc[good])
    return {
        "dip_mean_deg": float(np.mean(dips)),
        "dip_std_deg": float(np.std(dips)),
        "n": int(dips.size),
    }
