"""Is a compass capture one magnetic state, or two (a magnet attached for part of the time)?

Method: the hard-iron offset seen in short time windows, from the gyro. A world-fixed field seen
in the sensor frame obeys ḃ = −ω × b. If the readings carry an offset δ (m = b + δ), then
``ω × δ = ṁ + ω × m`` — linear in δ, so each window of a few seconds in which the device turns
about two or more axes gives its own offset by least squares, *without* needing the window to
cover the sphere and independently of the field strength. One magnetic state gives the same δ in
every window; a magnet attached for a while gives a run of windows with another δ.

Windows where the device hardly turns carry no information and are skipped. A run must last
``MIN_RUN_WINDOWS`` windows and hold ``MIN_STATE_FRACTION`` of the informative windows, so a
single bad window (a fast jerk, a magnet passing by) is not a second state.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import uniform_filter1d

WINDOW_S = 4.0
SMOOTH_S = 0.05  # moving average before differentiating the field (noise); same on both signals
MIN_ROTATION_RADPS2 = (
    0.05  # smallest eigenvalue of mean [ω]ₓᵀ[ω]ₓ: the window must turn about ≥ 2 axes
)
OFFSET_TOLERANCE_REL = 0.10  # windows within 10 % of the field of the main state's offset agree
MIN_RUN_WINDOWS = 3
MIN_STATE_FRACTION = 0.10


@dataclass
class MixedStateReport:
    mixed: bool
    checked: bool = True  # False when the capture had no gyro (the check needs it)
    start_s: float | None = None  # the second state's time span (when mixed)
    stop_s: float | None = None
    main_offset_gauss: list | None = (
        None  # offset of the main state, in the space of the readings given
    )
    other_offset_gauss: list | None = None
    offset_change_gauss: float = 0.0
    fraction: float = 0.0  # share of informative windows in the second state
    windows: list = field(
        default_factory=list
    )  # [(start_s, [δx, δy, δz]), ...] informative windows

    def reason(self) -> str:
        return (
            f"mixed magnetic states: the hard-iron offset changes by {self.offset_change_gauss * 100:.1f} µT "
            f"from {self.start_s:.1f} s to {self.stop_s:.1f} s ({self.fraction * 100:.0f} % of the turning; "
            f"e.g. a magnet attached part of the time) — calibrate each state on its own time range"
        )

    def as_dict(self) -> dict:
        out = dict(self.__dict__)
        out["windows"] = [[float(t), [float(x) for x in d]] for t, d in self.windows]
        return out


def _fill_gaps(time_s: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Linear interpolation over NaN rows (the 1056's compass dropouts)."""
    out = values.copy()
    for axis in range(3):
        good = np.isfinite(values[:, axis])
        if np.count_nonzero(good) >= 2 and not np.all(good):
            out[:, axis] = np.interp(time_s, time_s[good], values[good, axis])
    return out


def window_offsets(
    time_s: np.ndarray, mag: np.ndarray, gyro_dps: np.ndarray, window_s: float = WINDOW_S
) -> list[tuple[float, np.ndarray]]:
    """Offset δ (units of mag) in each window where the device turns: [(window start s, δ (3,))]."""
    t = np.asarray(time_s, dtype=float)
    if len(t) < 10:
        return []
    dt = float(np.median(np.diff(t)))
    if not dt > 0:
        return []
    m = _fill_gaps(t, np.asarray(mag, dtype=float))
    w = np.radians(np.asarray(gyro_dps, dtype=float))
    usable = np.all(np.isfinite(m), axis=1) & np.all(np.isfinite(w), axis=1)
    m, w = np.where(usable[:, None], m, 0.0), np.where(usable[:, None], w, 0.0)
    k = max(1, int(round(SMOOTH_S / dt)))
    m_s = uniform_filter1d(m, k, axis=0)
    w_s = uniform_filter1d(w, k, axis=0)
    rhs = np.gradient(m_s, t, axis=0) + np.cross(w_s, m_s)  # = ω × δ
    per = max(10, int(round(window_s / dt)))
    out = []
    for start in range(0, len(t) - per + 1, per):
        sl = slice(start, start + per)
        keep = usable[sl]
        if np.count_nonzero(keep) < per // 2:
            continue
        wx, wy, wz = w_s[sl][keep].T
        zero = np.zeros_like(wx)
        skew = np.stack(
            [
                np.stack([zero, -wz, wy], -1),
                np.stack([wz, zero, -wx], -1),
                np.stack([-wy, wx, zero], -1),
            ],
            1,
        )  # [ω]ₓ (n, 3, 3)
        a = skew.reshape(-1, 3)
        ata = a.T @ a
        if np.linalg.eigvalsh(ata / len(wx))[0] < MIN_ROTATION_RADPS2:
            continue
        out.append((float(t[start]), np.linalg.solve(ata, a.T @ rhs[sl][keep].reshape(-1))))
    return out


def detect_mixed_states(
    time_s: np.ndarray, mag: np.ndarray, gyro_dps: np.ndarray | None, field_gauss: float
) -> MixedStateReport:
    """Look for a second magnetic state. mag (N, 3) in any consistent units (gauss), gyro °/s."""
    if gyro_dps is None or not np.any(np.isfinite(np.asarray(gyro_dps, dtype=float))):
        return MixedStateReport(False, checked=False)
    windows = window_offsets(time_s, mag, gyro_dps)
    if len(windows) < 2 * MIN_RUN_WINDOWS:
        return MixedStateReport(False, windows=windows)
    offsets = np.array([d for _, d in windows])
    tolerance = OFFSET_TOLERANCE_REL * field_gauss
    # main state: the window with most neighbours within tolerance, and those neighbours
    close = np.linalg.norm(offsets[:, None, :] - offsets[None, :, :], axis=2) <= tolerance
    seed = int(np.argmax(close.sum(axis=1)))
    main = np.median(offsets[close[seed]], axis=0)
    off = np.linalg.norm(offsets - main, axis=1) > tolerance
    # the longest run of consecutive informative windows that disagree with the main state and
    # agree with each other
    best = (0, 0)
    i = 0
    while i < len(windows):
        if not off[i]:
            i += 1
            continue
        j = i + 1
        while (
            j < len(windows)
            and off[j]
            and np.linalg.norm(offsets[j] - np.median(offsets[i:j], axis=0)) <= tolerance
        ):
            j += 1
        if j - i > best[1] - best[0]:
            best = (i, j)
        i = j
    run = best[1] - best[0]
    report = MixedStateReport(False, windows=windows, main_offset_gauss=main.tolist())
    if run >= MIN_RUN_WINDOWS and run >= MIN_STATE_FRACTION * len(windows):
        other = np.median(offsets[best[0] : best[1]], axis=0)
        report.mixed = True
        report.start_s = windows[best[0]][0]
        report.stop_s = windows[best[1] - 1][0] + WINDOW_S
        report.other_offset_gauss = other.tolist()
        report.offset_change_gauss = float(np.linalg.norm(other - main))
        report.fraction = run / len(windows)
    return report
