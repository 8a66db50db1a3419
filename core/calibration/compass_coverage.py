"""Which field directions a compass capture really saw, and whether a fit is physically plausible.

MotionCal's regions are counted on readings *through the current fit*. That is only honest when
the fit describes a turning device: on a still board the fit is a tiny sphere around the noise
cloud (0.002 G), and the noise then points every way, lighting every region. So:

- a fit is **plausible** when its field strength is the Earth's (0.22–0.67 G) and, when the
  local field is known (entered, or the world model), within ``PLAUSIBLE_FIELD_REL`` of it;
- coverage is counted through a plausible fit only; otherwise through the fallback centre (the
  profile's offset, or none), i.e. the directions the raw readings point in. Noise of ~1 mG on a
  0.5 G field moves a direction by 0.1°, so a still board then covers the one region it faces.

Also the offset's uncertainty: a block jackknife over time, so that what a partial capture
leaves undetermined (a direction never seen) shows up, not only the sensor noise.
"""

from __future__ import annotations

import numpy as np

from imuscope.core.calibration.compass_quality import (
    EARTH_FIELD_RANGE_GAUSS,
    N_REGIONS,
    region_index,
)

# The world model is within ±10 % (worst case, data in world_field.py); a building's steel moves
# the local field by 10–20 % more. Beyond 30 % the fit is not the local field.
PLAUSIBLE_FIELD_REL = 0.30
JACKKNIFE_BLOCKS = 10


def implausible_field_reason(
    fitted_field_gauss: float, expected_field_gauss: float | None = None
) -> str | None:
    """Why a fitted field strength (G) cannot be the local field, or None when it can."""
    lo, hi = EARTH_FIELD_RANGE_GAUSS
    if not lo <= fitted_field_gauss <= hi:
        return (
            f"fitted field {fitted_field_gauss:.3g} G is outside the Earth's {lo}–{hi} G (the readings do not "
            f"trace a turning device's sphere)"
        )
    if (
        expected_field_gauss
        and abs(fitted_field_gauss / expected_field_gauss - 1.0) > PLAUSIBLE_FIELD_REL
    ):
        return (
            f"fitted field {fitted_field_gauss:.3g} G is more than {PLAUSIBLE_FIELD_REL:.0%} from the expected "
            f"{expected_field_gauss:.3g} G"
        )
    return None


def coverage_directions(
    raw_gauss: np.ndarray, correction=None, fallback_offset_gauss=None
) -> np.ndarray:
    """Field directions (N, 3, not normalised) to count regions on: through ``correction`` (a
    plausible fit's CompassCorrection) if given, else raw readings minus the fallback offset."""
    raw = np.asarray(raw_gauss, dtype=float).reshape(-1, 3)
    if correction is not None:
        return correction.apply(raw)
    return raw - (
        np.zeros(3)
        if fallback_offset_gauss is None
        else np.asarray(fallback_offset_gauss, dtype=float)
    )


def counts_of(directions: np.ndarray) -> np.ndarray:
    """Readings per region (100,) ints; zero-length vectors count nowhere."""
    d = np.asarray(directions, dtype=float).reshape(-1, 3)
    d = d[np.all(np.isfinite(d), axis=1) & (np.linalg.norm(d, axis=1) > 0)]
    if not len(d):
        return np.zeros(N_REGIONS, dtype=int)
    return np.bincount(region_index(d), minlength=N_REGIONS)


def regions_covered(counts: np.ndarray, min_readings: int = 3) -> int:
    """Regions holding at least ``min_readings`` readings (green dots)."""
    return int(np.count_nonzero(np.asarray(counts) >= min_readings))


def sphere_centre(points: np.ndarray) -> np.ndarray:
    """Linear least-squares sphere centre (3,) of points (N, 3): |p|² = 2 p·c + k."""
    design = np.column_stack([2.0 * points, np.ones(len(points))])
    solution, *_ = np.linalg.lstsq(design, np.sum(points**2, axis=1), rcond=None)
    return solution[:3]


def jackknife_offset_sigma(
    raw_gauss: np.ndarray, shape: np.ndarray | None = None, blocks: int = JACKKNIFE_BLOCKS
) -> np.ndarray:
    """1-σ uncertainty (3,) in G of a hard-iron offset fitted to time-ordered readings (N, 3).

    ``shape``: the soft-iron matrix the offset is fitted through (sphere in ``shape·m`` space);
    None for identity. Leave-one-block-out over ``blocks`` contiguous stretches:
    σ² = (B − 1)/B · Σ (c₋ᵢ − c̄)².
    """
    raw = np.asarray(raw_gauss, dtype=float).reshape(-1, 3)
    raw = raw[np.all(np.isfinite(raw), axis=1)]
    shape = np.eye(3) if shape is None else np.asarray(shape, dtype=float)
    space = raw @ shape.T
    edges = np.linspace(0, len(space), blocks + 1).astype(int)
    centres = []
    for i in range(blocks):
        keep = np.ones(len(space), dtype=bool)
        keep[edges[i] : edges[i + 1]] = False
        if np.count_nonzero(keep) >= 4:
            centres.append(np.linalg.solve(shape, sphere_centre(space[keep])))
    if len(centres) < 2:
        return np.full(3, np.inf)
    centres = np.array(centres)
    n = len(centres)
    return np.sqrt((n - 1) / n * np.sum((centres - centres.mean(axis=0)) ** 2, axis=0))
