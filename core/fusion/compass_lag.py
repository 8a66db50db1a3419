"""The compass's delay behind the gyro, found in a recording, and taken out before fusion.

Many IMUs deliver the magnetometer later than the gyro and accelerometer of the same sample (the
1056's report measured ~12 ms; BROAD's IMU shows 3.1–3.3 samples, 11 ms, in every one of its 14
shared trials). A filter that fuses each compass reading with the gyro sample beside it sees the
field where the board pointed ~11 ms earlier: while turning at 300 °/s that is a 3° heading error
in every reading. Offline, the whole recording is at hand, so each compass reading can be paired
with the sample it belongs to.

The delay comes from the recording itself: a world-fixed field seen in the sensor frame changes as
ḃ = −ω × b, so the lag that best correlates the compass's ḃ with −ω × b is the delay
(the cross-check of ``imuscope.core.calibration.latency``, here leaving out every sample near a missing
compass reading, which an interpolated gap would otherwise fill with a field that does not turn;
refined between samples by a parabola). It is measured on the ≤ 65 536 samples with the most
rotation, so an hour-long log costs what a four-minute one does. Without enough rotation there is nothing to measure, and nothing much to
correct either: the error a delay causes grows with the rate of turn.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from scipy.ndimage import minimum_filter1d, uniform_filter1d

from imuscope.core.calibration.latency import MIN_ROTATION_DPS, _parabolic
from imuscope.core.fusion.inputs import EngineInputs

MAX_LAG_S = 0.1  # longest delay looked for; 1056: 12 ms, BROAD: 11 ms
WINDOW_SAMPLES = 65536  # the most-rotating stretch the delay is measured on
MIN_PEAK_CORRELATION = 0.1  # below it the compass's change does not follow the gyro's turns


@dataclass(frozen=True)
class CompassLag:
    """The delay used: ``samples`` (fractional, ≥ 0) and where it came from (``source``: "profile",
    "measured", "set", or "none" with ``reason``)."""

    samples: float
    source: str
    reason: str = ""


def measure_compass_lag(inputs: EngineInputs, nominal_dt_s: float) -> CompassLag:
    """The compass's delay behind the gyro in ``inputs``, samples (0 with a reason when it cannot
    be measured)."""
    n = len(inputs)
    max_lag = max(1, int(round(MAX_LAG_S / nominal_dt_s)))
    if n < 8 * max_lag or inputs.mag_ok.sum() < 4 * max_lag:
        return CompassLag(0.0, "none", "too few compass readings to measure the compass delay")
    rate2 = np.sum(inputs.gyro_dps**2, axis=1)
    start = 0
    if n > WINDOW_SAMPLES:  # the window with the most rotation (sum of squared rates)
        energy = np.concatenate([[0.0], np.cumsum(rate2)])
        start = int(np.argmax(energy[WINDOW_SAMPLES:] - energy[:-WINDOW_SAMPLES]))
    window = slice(start, start + WINDOW_SAMPLES)
    rms_rate = float(np.sqrt(np.mean(rate2[window])))
    if rms_rate < MIN_ROTATION_DPS:
        return CompassLag(
            0.0,
            "none",
            f"the board hardly turned (RMS rate {rms_rate:.0f} °/s): no compass "
            "delay to measure, and little for one to spoil",
        )
    correlation = lag_correlation(
        inputs.time_s[window],
        inputs.gyro_dps[window],
        inputs.mag_gauss[window],
        inputs.mag_ok[window],
        max_lag,
    )
    if not np.isfinite(correlation).any():
        return CompassLag(0.0, "none", "the compass delay could not be measured")
    peak = int(np.nanargmax(correlation))
    if correlation[peak] < MIN_PEAK_CORRELATION:
        return CompassLag(
            0.0,
            "none",
            f"the compass does not follow the turns (correlation "
            f"{correlation[peak]:.2f}): disturbed or uncalibrated",
        )
    if peak == max_lag:
        return CompassLag(0.0, "none", f"no compass delay up to {MAX_LAG_S * 1000:g} ms fits")
    return CompassLag(max(0.0, _parabolic(-correlation, peak)), "measured")


def lag_correlation(time_s, gyro_dps, mag, mag_ok, max_lag: int) -> np.ndarray:
    """(max_lag + 1,) correlation of the compass's ḃ(t) with −ω(t − k) × b(t) for k = 0…max_lag,
    over the samples whose smoothed derivative saw no missing reading (NaN: too few of them).
    Both signals are smoothed over 20 ms first: the derivative of a noisy compass is mostly noise."""
    t = np.asarray(time_s, dtype=float)
    n = len(t)
    out = np.full(max_lag + 1, np.nan)
    if mag_ok.sum() < 2:
        return out
    m = np.empty((n, 3))
    for axis in range(3):  # something finite under the gaps, for the filters; never used below
        m[:, axis] = np.interp(t, t[mag_ok], mag[mag_ok, axis])
    step_s = float(np.median(np.diff(t)))
    if not step_s > 0:  # most time stamps repeated (a damaged log): no rate to measure a lag at
        return out
    w = np.radians(gyro_dps)
    width = max(1, int(round(0.02 / step_s)))
    m = uniform_filter1d(m, width, axis=0)
    w = uniform_filter1d(w, width, axis=0)
    mdot = np.gradient(m, t, axis=0)
    usable = minimum_filter1d(mag_ok.astype(np.uint8), 2 * (width + 1) + 1) > 0
    for lag in range(max_lag + 1):
        keep = usable[lag:]
        if keep.sum() < 4 * max_lag:
            continue
        a = mdot[lag:][keep]
        b = -np.cross(w[: n - lag][keep], m[lag:][keep])
        out[lag] = np.sum(a * b) / np.sqrt(np.sum(a * a) * np.sum(b * b))
    return out


def undelay_compass(inputs: EngineInputs, lag_samples: float) -> EngineInputs:
    """``inputs`` with each sample's compass reading taken ``lag_samples`` later (interpolated
    between the two readings around it), so it is the field at that sample's own time. The last
    samples, whose reading would come after the recording ends, and any sample next to a missing
    reading, have none (6D updates)."""
    if lag_samples <= 0.0 or len(inputs) < 2:
        return inputs
    n = len(inputs)
    position = np.arange(n) + lag_samples
    first = np.floor(position).astype(int)
    fraction = (position - first)[:, None]
    inside = first + 1 < n
    first = np.minimum(first, n - 2)
    ok = inside & inputs.mag_ok[first] & inputs.mag_ok[first + 1]
    mag = (1.0 - fraction) * inputs.mag_gauss[first] + fraction * inputs.mag_gauss[first + 1]
    return replace(inputs, mag_gauss=np.where(ok[:, None], mag, np.nan), mag_ok=ok)


def bridge_compass_gaps(inputs: EngineInputs, max_gap_s: float = 0.1) -> EngineInputs:
    """``inputs`` with each compass dropout of at most ``max_gap_s`` filled by linear interpolation
    between the readings around it (longer gaps, and a gap at either end, stay missing).

    Why: offline VQF, given the 1056's dropouts (~7 samples without compass each second) as
    missing readings, loses most of its heading accuracy (simulated figure-eight: 0.82° RMS, and
    0.11° with no dropouts); over 28 ms the field in the sensor frame moves little and nearly
    linearly, and bridged it scores as if there were none."""
    ok = inputs.mag_ok
    if ok.all() or not ok.any():
        return inputs
    t = inputs.time_s
    index = np.flatnonzero(ok)
    before = (
        np.searchsorted(index, np.arange(len(t)), side="right") - 1
    )  # last reading at or before
    after = np.minimum(before + 1, len(index) - 1)
    left, right = index[np.maximum(before, 0)], index[after]
    fill = ~ok & (before >= 0) & (right > left) & (t[right] - t[left] <= max_gap_s + 1e-9)
    if not fill.any():
        return inputs
    rows = np.flatnonzero(fill)
    weight = ((t[rows] - t[left[rows]]) / (t[right[rows]] - t[left[rows]]))[:, None]
    mag = inputs.mag_gauss.copy()
    mag[rows] = (1.0 - weight) * inputs.mag_gauss[left[rows]] + weight * inputs.mag_gauss[
        right[rows]
    ]
    return replace(inputs, mag_gauss=mag, mag_ok=ok | fill)
