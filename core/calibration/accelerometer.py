"""Accelerometer offsets and gains from the board held still in several orientations.

At rest an accelerometer feels gravity alone, 1 g, whatever its orientation; a reading of
``a`` with per-axis offset ``b`` and gain ``k`` is corrected as ``(a − b) / k``. Holding the board
still on its six faces (or in more orientations) and fitting ``b`` and ``k`` so that every still
mean has a norm of 1 g is the classic multi-position calibration (no turntable needed). Each
axis must have pointed up and down (± ``MIN_AXIS_G``), or its offset and gain cannot be told
apart; the residual says how well the 6-parameter model fits.

Still orientations come from the stationary detector (``imuscope.core.motion.zupt``: the hand-held thresholds,
the accelerometer's norm allowed 0.1 g off)
in runs of at least ``MIN_HOLD_S``; holds in the same orientation (within ``SAME_ORIENTATION_DEG``)
are merged into one point, so holding one face longer does not weigh it more.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import least_squares

from imuscope.core.samples import SampleBlock
from imuscope.core.motion.zupt import StationaryDetector, ZuptParams

MIN_HOLD_S = 1.0
SAME_ORIENTATION_DEG = 15.0
MIN_ORIENTATIONS = 6
MIN_AXIS_G = 0.8  # each axis must have read at least this much up and down
MAX_RESIDUAL_MG = 5.0  # RMS of |corrected| − 1 g over the orientations
MAX_GAIN_ERROR = 0.1  # a gain outside 1 ± this is a broken sensor or a mistaken capture
EDGE_S = 0.2  # left out at each end of a hold: the detector's window reaches into the motion
# the hand-held detector, with room in the norm for the very errors being calibrated (a 2 % gain
# and 20 mg offset read 1 g as 1.04 g); the gyro still says whether the board was held still
HOLD_DETECTOR = ZuptParams(acc_tolerance_g=0.1)


@dataclass
class AccelerometerCalibration:
    accepted: bool
    reason: str = ""
    offset_g: list | None = None  # subtract from the readings, g
    gain: list | None = None  # then divide by this, per axis
    residual_mg: float | None = None  # RMS of |corrected mean| − 1 g over the orientations
    redundancy: int = (
        0  # orientations beyond the 6 unknowns: with none, the residual checks nothing
    )
    orientations: list | None = None  # the still means used, g (one per distinct orientation)
    axis_range_g: list | None = None  # [[min, max] per axis] over those means
    holds: int = 0  # still runs found, before merging the same orientations

    def as_json(self) -> dict:
        return asdict(self)


def still_orientations(
    block: SampleBlock, min_hold_s: float = MIN_HOLD_S
) -> tuple[np.ndarray, int]:
    """(the mean accelerometer reading of each distinct still orientation (k, 3) g, the number of
    still runs found)."""
    if len(block) < 10:
        return np.zeros((0, 3)), 0
    dt = float(np.median(np.diff(block.time_s)))
    still = (
        StationaryDetector(HOLD_DETECTOR, dt).detect(block.acc_g, block.gyro_dps, dt)
        & block.acc_valid
    )
    edges = np.flatnonzero(np.diff(np.r_[0, still.astype(np.int8), 0]))
    edge_n = int(round(EDGE_S / dt))
    means = []
    for start, stop in zip(edges[0::2], edges[1::2]):
        start, stop = start + edge_n, stop - edge_n
        if stop > start and block.time_s[stop - 1] - block.time_s[start] >= min_hold_s - 2 * EDGE_S:
            means.append(block.acc_g[start:stop].mean(axis=0))
    holds = len(means)
    merged: list[list[np.ndarray]] = []
    for mean in means:
        direction = mean / np.linalg.norm(mean)
        for group in merged:
            ref = group[0] / np.linalg.norm(group[0])
            if np.degrees(np.arccos(np.clip(direction @ ref, -1.0, 1.0))) < SAME_ORIENTATION_DEG:
                group.append(mean)
                break
        else:
            merged.append([mean])
    return np.array([np.mean(group, axis=0) for group in merged]).reshape(-1, 3), holds


def fit_offset_and_gain(points_g: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(offset g, gain, RMS residual mg) making |(point − offset) / gain| = 1 g for every point."""

    def residual(params):
        offset, gain = params[:3], params[3:]
        return np.linalg.norm((points_g - offset) / gain, axis=1) - 1.0

    fit = least_squares(residual, np.r_[np.zeros(3), np.ones(3)], method="lm")
    offset, gain = fit.x[:3], fit.x[3:]
    return offset, gain, float(1e3 * np.sqrt(np.mean(residual(fit.x) ** 2)))


def calibrate_accelerometer(block: SampleBlock) -> AccelerometerCalibration:
    """Offsets and gains from the still orientations of ``block``, or a refusal saying what is missing."""
    points, holds = still_orientations(block)
    result = AccelerometerCalibration(False, holds=holds, orientations=points.tolist())
    if len(points):
        result.axis_range_g = [
            [float(points[:, i].min()), float(points[:, i].max())] for i in range(3)
        ]
    found = f"{len(points)} still orientation{'s' * (len(points) != 1)} found"
    hold = f"hold the board still for {MIN_HOLD_S:g} s or more on each of its six faces"
    if not len(points):
        result.reason = f"no still orientation found: {hold}"
        return result
    missing = [
        f"{axis} {sign}"
        for i, axis in enumerate("xyz")
        for sign, reached in (
            ("up", points[:, i].max() >= MIN_AXIS_G),
            ("down", points[:, i].min() <= -MIN_AXIS_G),
        )
        if not reached
    ]
    if missing:  # an axis never up and down: its offset and its gain cannot be told apart
        result.reason = f"{found}, the {', '.join(missing)} face{'s' * (len(missing) > 1)} never pointed up: {hold}"
        return result
    if len(points) < MIN_ORIENTATIONS:
        result.reason = f"{found}, at least {MIN_ORIENTATIONS} needed: {hold}"
        return result
    offset, gain, residual_mg = fit_offset_and_gain(points)
    result.offset_g, result.gain, result.residual_mg = offset.tolist(), gain.tolist(), residual_mg
    result.redundancy = len(points) - 6
    if np.any(np.abs(gain - 1.0) > MAX_GAIN_ERROR):
        result.reason = f"gains {np.round(gain, 3).tolist()} are more than {MAX_GAIN_ERROR:.0%} from 1: not a still capture?"
    elif residual_mg > MAX_RESIDUAL_MG:
        result.reason = (
            f"the orientations disagree by {residual_mg:.1f} mg RMS after the fit (limit {MAX_RESIDUAL_MG:g}): "
            "the board moved during a hold, or was not still long enough"
        )
    else:
        result.accepted = True
    return result


def correct_accelerometer(acc_g: np.ndarray, offset_g, gain) -> np.ndarray:
    """Readings (N, 3) g corrected with an offset and gains."""
    return (np.asarray(acc_g, dtype=float) - np.asarray(offset_g, dtype=float)) / np.asarray(
        gain, dtype=float
    )
