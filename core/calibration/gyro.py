"""Gyro offsets (with uncertainty), stillness verification and drift from a still capture.

Definitions (°/s is angular rate, per axis, sensor frame):
- ``offsets_dps``: the mean rate while still — subtract it from the readings.
- ``offsets_sigma_dps``: the standard uncertainty of that mean (block averaging, so slow bias
  wander is not mistaken for white noise).
- ``noise_dps``: the standard deviation of the readings about the fitted line.
- ``drift_dps_per_s``: the rate of change of the bias, °/s per s, the slope of a straight line
  fitted to the still readings (needs ≥ ``MIN_DRIFT_DURATION_S``); its σ from the fit residuals.
- ``angle_drift_dps``: the rate at which an uncorrected integrated angle drifts at rest over the
  capture, = the mean rate (the report's "drift at rest, 0.04–0.06 °/s"). The seed engine uses
  it as its constant per-device correction; after subtracting ``offsets_dps`` the angle drifts
  only by the bias change, ``drift_dps_per_s``·t.

Stillness: a 0.25 s moving average of each gyro axis must stay within ``max_rate_dev_dps`` of
its median, and the 0.25 s average accelerometer norm within ``max_acc_norm_dev_g`` of its
median (and its direction within ``max_tilt_deg``). Otherwise the capture is refused, saying
where and by how much it moved.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.ndimage import uniform_filter1d

from imuscope.core.samples import SampleBlock

MIN_STILL_DURATION_S = 2.0
MIN_DRIFT_DURATION_S = 60.0
SMOOTH_S = 0.25


@dataclass
class StillnessLimits:
    max_rate_dev_dps: float = 0.5  # 0.25 s-average rate about its median; hand tremor is ≥ 1 °/s
    max_acc_norm_dev_g: float = 0.01
    max_tilt_deg: float = 1.0


@dataclass
class StillnessReport:
    still: bool
    reason: str = ""
    max_rate_dev_dps: float = 0.0
    max_acc_norm_dev_g: float | None = None
    max_tilt_deg: float | None = None
    first_motion_s: float | None = None

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass
class GyroCalibration:
    accepted: bool
    reason: str = ""
    offsets_dps: list | None = None
    offsets_sigma_dps: list | None = None
    noise_dps: list | None = None
    drift_dps_per_s: list | None = None
    drift_sigma_dps_per_s: list | None = None
    angle_drift_dps: list | None = None
    duration_s: float = 0.0
    samples: int = 0
    stillness: dict = field(default_factory=dict)

    def as_json(self) -> dict:
        return asdict(self)


def _smooth(values: np.ndarray, dt_s: float) -> np.ndarray:
    k = max(1, int(round(SMOOTH_S / dt_s)))
    return uniform_filter1d(values, k, axis=0, mode="nearest")


def check_stillness(
    block: SampleBlock, limits: StillnessLimits = StillnessLimits()
) -> StillnessReport:
    """Did the device stay still? Gyro and (when present) accelerometer checks."""
    t = block.time_s
    if len(t) < 10 or block.duration_s <= 0:
        return StillnessReport(False, "capture too short to judge stillness")
    dt = float(np.median(np.diff(t)))
    gyro_ok = block.gyro_valid
    gyro = block.gyro_dps[gyro_ok]
    smooth = _smooth(gyro, dt)
    rate_dev = np.abs(smooth - np.median(gyro, axis=0))
    worst = np.unravel_index(int(np.argmax(rate_dev)), rate_dev.shape)
    report = StillnessReport(True, max_rate_dev_dps=float(rate_dev.max()))
    problems = []
    if report.max_rate_dev_dps > limits.max_rate_dev_dps:
        moving = np.flatnonzero(np.any(rate_dev > limits.max_rate_dev_dps, axis=1))
        report.first_motion_s = float(t[gyro_ok][moving[0]])
        problems.append(
            f"turned: gyro {'xyz'[worst[1]]} {report.max_rate_dev_dps:.2f} °/s away from its rest value "
            f"at {float(t[gyro_ok][worst[0]]):.2f} s (limit {limits.max_rate_dev_dps:g} °/s)"
        )
    if block.has_sensor("acc"):
        acc = block.acc_g[block.acc_valid]
        acc_s = _smooth(acc, dt)
        norm = np.linalg.norm(acc_s, axis=1)
        norm_dev = np.abs(norm - np.median(norm))
        report.max_acc_norm_dev_g = float(norm_dev.max())
        reference = np.median(acc, axis=0)
        cos = acc_s @ reference / (norm * np.linalg.norm(reference))
        tilt = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
        report.max_tilt_deg = float(tilt.max())
        t_acc = t[block.acc_valid]
        if report.max_acc_norm_dev_g > limits.max_acc_norm_dev_g:
            at = float(t_acc[int(np.argmax(norm_dev))])
            report.first_motion_s = min(report.first_motion_s or at, at)
            problems.append(
                f"moved: accelerometer norm {report.max_acc_norm_dev_g * 1000:.0f} mg off at {at:.2f} s "
                f"(limit {limits.max_acc_norm_dev_g * 1000:.0f} mg)"
            )
        if report.max_tilt_deg > limits.max_tilt_deg:
            at = float(t_acc[int(np.argmax(tilt))])
            first = float(t_acc[np.flatnonzero(tilt > limits.max_tilt_deg)[0]])
            report.first_motion_s = min(report.first_motion_s or first, first)
            problems.append(
                f"tilted: {report.max_tilt_deg:.1f}° at {at:.2f} s (limit {limits.max_tilt_deg:g}°)"
            )
    if problems:
        report.still = False
        report.reason = "not still — " + "; ".join(problems)
    return report


def _block_sigma(residual: np.ndarray, n_blocks: int = 10) -> np.ndarray:
    """σ of the mean from the spread of block means (robust to correlated noise), (3,)."""
    n = len(residual)
    white = residual.std(axis=0, ddof=1) / np.sqrt(n)
    if n < 20 * n_blocks:
        return white
    means = np.array([b.mean(axis=0) for b in np.array_split(residual, n_blocks)])
    return np.maximum(white, means.std(axis=0, ddof=1) / np.sqrt(n_blocks))


def calibrate_gyro(
    block: SampleBlock, limits: StillnessLimits = StillnessLimits()
) -> GyroCalibration:
    """Offsets (and drift when long enough) from a still capture; refused when it moved."""
    if not block.has_sensor("gyro"):
        return GyroCalibration(False, "the capture has no gyro readings")
    t = block.time_s[block.gyro_valid]
    gyro = block.gyro_dps[block.gyro_valid]
    duration = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    # n samples cover n intervals: 500 samples at 4 ms are a 2 s capture, though 1.996 s apart
    covered_s = duration + (float(np.median(np.diff(t))) if len(t) > 1 else 0.0)
    if covered_s < MIN_STILL_DURATION_S - 1e-9:
        return GyroCalibration(
            False,
            f"capture of {duration:.1f} s is too short; hold still ≥ {MIN_STILL_DURATION_S:g} s",
            duration_s=duration,
            samples=len(t),
        )
    stillness = check_stillness(block, limits)
    out = GyroCalibration(
        stillness.still,
        stillness.reason,
        duration_s=duration,
        samples=int(len(t)),
        stillness=stillness.as_dict(),
    )
    mean = gyro.mean(axis=0)
    out.offsets_dps = mean.tolist()
    out.angle_drift_dps = mean.tolist()
    tc = t - t.mean()
    if duration >= MIN_DRIFT_DURATION_S:
        slope = (tc @ (gyro - mean)) / (tc @ tc)
        residual = gyro - mean - np.outer(tc, slope)
        dof = max(len(t) - 2, 1)
        # slope σ from residuals thinned to ~1 s blocks (the residual is not white: bias walk)
        block_n = max(1, int(round(1.0 / float(np.median(np.diff(t))))))
        nb = len(t) // block_n
        rb = residual[: nb * block_n].reshape(nb, block_n, 3).mean(axis=1)
        tb = tc[: nb * block_n].reshape(nb, block_n).mean(axis=1)
        sigma_slope = np.sqrt(
            np.sum(rb**2, axis=0) / max(nb - 2, 1) / np.sum((tb - tb.mean()) ** 2)
        )
        out.drift_dps_per_s = slope.tolist()
        out.drift_sigma_dps_per_s = sigma_slope.tolist()
        out.noise_dps = np.sqrt(np.sum(residual**2, axis=0) / dof).tolist()
        out.offsets_sigma_dps = _block_sigma(residual).tolist()
    else:
        residual = gyro - mean
        out.noise_dps = residual.std(axis=0, ddof=1).tolist()
        out.offsets_sigma_dps = _block_sigma(residual).tolist()
    return out


STRETCH_WINDOW_S = 1.0  # still_stretches: judged in windows this long…
STRETCH_STEP_S = 0.5  # …starting this far apart


def still_stretches(
    block: SampleBlock,
    limits: StillnessLimits | None = None,
    min_duration_s: float = MIN_STILL_DURATION_S,
) -> list[tuple[float, float]]:
    """Where a log holds still: [(start s, stop s)] of every stretch at least ``min_duration_s``
    long that :func:`check_stillness` accepts as a whole, longest first (what a gyro calibration
    of a replay can use).

    Windows of STRETCH_WINDOW_S every STRETCH_STEP_S are judged on the 0.25 s-average gyro rate
    about the window's median (vectorised); runs of still windows are joined, then each run is
    checked whole and cut at its first motion if a slow tilt or drift shows only over the run.
    """
    limits = limits or StillnessLimits()
    if not block.has_sensor("gyro") or len(block) < 10:
        return []
    good = block.gyro_valid
    t, gyro = block.time_s[good], block.gyro_dps[good]
    dt = float(np.median(np.diff(t)))
    if not dt > 0:
        return []
    window, step = max(2, round(STRETCH_WINDOW_S / dt)), max(1, round(STRETCH_STEP_S / dt))
    if len(t) < window:
        return []
    smooth = _smooth(gyro, dt)
    views = np.lib.stride_tricks.sliding_window_view(smooth, window, axis=0)[
        ::step
    ]  # (W, 3, window)
    deviation = np.abs(views - np.median(views, axis=2, keepdims=True)).max(axis=(1, 2))
    still = deviation <= limits.max_rate_dev_dps
    starts = np.arange(len(still)) * step
    stretches = []
    i = 0
    while i < len(still):
        if not still[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(still) and still[j + 1]:
            j += 1
        start_s, stop_s = float(t[starts[i]]), float(t[min(starts[j] + window - 1, len(t) - 1)])
        while stop_s - start_s >= min_duration_s:  # the run as a whole, cut at its first motion
            report = check_stillness(block.slice_time(start_s, stop_s), limits)
            if report.still:
                stretches.append((start_s, stop_s))
                break
            if report.first_motion_s is None or report.first_motion_s <= start_s:
                break
            stop_s = report.first_motion_s - SMOOTH_S
        i = j + 1
    return sorted(stretches, key=lambda s: s[0] - s[1])
