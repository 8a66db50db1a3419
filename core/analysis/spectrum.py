"""Amplitude spectral density of the sensors over a stretch of a log (Welch's method, scipy).

Where the Allan deviation tells how noise averages down, the spectrum tells *where in frequency*
the signal is: vibration lines (a motor, a walking cadence), the noise floor a filter has to live
with, and what the data interval (host-side averaging) cuts off.

- **ASD** per axis in unit/√Hz, one-sided: the square root of ``scipy.signal.welch``'s density,
  Hann windows of a power-of-two length (a quarter of the stretch, at most
  :data:`MAX_SEGMENT`), half overlapping, each detrended linearly (bias, gravity and slow
  drift out).
- **noise floor**: the median ASD over the upper half of the band (fs/4 … fs/2), which hand,
  foot or vehicle motion hardly reaches. White noise of σ per sample gives σ·√(2/fs) there, which
  is √2 times the Allan white-noise coefficient N of ``imuscope.core.analysis.allan`` (one-sided against two-sided).
  On a moving board, impacts reach that band too: the report says how much of the stretch the
  stationary detector calls still, and the text warns below 95 %.
- **lines**: local maxima standing :data:`LINE_FACTOR` times above the running median of the
  spectrum, the :data:`MAX_LINES` strongest per axis. Their frequency is refined between bins, and
  their RMS amplitude is the square root of the power over the line's bins, less the floor's
  (a sinusoid of amplitude A reads A/√2).

Welch needs evenly spaced samples: the readings are interpolated linearly onto a grid at the
median interval, which bridges the short gaps of real recordings (a few lost packets, a compass
dropout) and drops repeated time stamps. A stretch with a silence (``imuscope.core.timebase.silence_s``)
or too few samples is refused with the reason, and a sensor with more than
:data:`MAX_BRIDGED_FRACTION` of its grid bridged is left out, with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from imuscope.core.samples import SampleBlock

MIN_SAMPLES = 256  # ~1 s at 4 ms: a handful of averaged segments of 64 samples
MAX_SEGMENT = 4096  # 16 s at 4 ms: 0.06 Hz resolution, enough for a walking cadence
LINE_FACTOR = 10.0  # a line stands this many times above the running median (20 dB)
MAX_LINES = 5
LINE_HALF_WIDTH_BINS = 3  # a Hann window's main lobe is ±2 bins; one more for a line between bins
MIN_LINE_RMS = (
    1e-9  # sensor units; far below any IMU's resolution (the 1056 steps 2e-4 g, 0.02 °/s, 1e-4 G):
)
# a constant channel's rounding noise has "lines" of 1e-19
MAX_BRIDGED_FRACTION = 0.05
STILL_FOR_NOISE = (
    0.95  # below this share of still samples, the floor is not the sensor's noise alone
)
SENSORS = (
    ("acc", "acc_g", "acc_valid", "g"),
    ("gyro", "gyro_dps", "gyro_valid", "°/s"),
    ("mag", "mag_gauss", "mag_valid", "G"),
)


@dataclass
class Line:
    """A spectral line: its frequency (Hz) and RMS amplitude (the sensor's unit)."""

    freq_hz: float
    rms: float


@dataclass
class SensorSpectrum:
    sensor: str  # "acc", "gyro" or "mag"
    unit: str  # "g", "°/s" or "G"
    freq_hz: np.ndarray  # (M,)
    asd: np.ndarray  # (M, 3), unit/√Hz
    floor: np.ndarray  # (3,), unit/√Hz
    lines: dict = field(default_factory=dict)  # "x" → [Line, …], strongest first


@dataclass
class SpectrumReport:
    samples: int
    duration_s: float
    sample_interval_s: float
    resolution_hz: float
    sensors: dict = field(default_factory=dict)  # sensor → SensorSpectrum
    left_out: dict = field(default_factory=dict)  # sensor → why it has no spectrum
    bridged: dict = field(
        default_factory=dict
    )  # sensor → share of the grid with no reading of its own
    still_fraction: float = float(
        "nan"
    )  # share of the samples the (hand-held) stationary detector calls still


def spectrum_report(block: SampleBlock) -> SpectrumReport:
    """The spectra of ``block``'s accelerometer, gyroscope and compass (ValueError with the
    reason when the stretch cannot give any)."""
    times, keep, interval_s = _even_grid(block)
    n = len(times)
    segment = min(MAX_SEGMENT, 1 << int(np.log2(n // 4)))
    report = SpectrumReport(
        samples=n,
        duration_s=float(times[-1] - times[0]),
        sample_interval_s=interval_s,
        resolution_hz=1.0 / (segment * interval_s),
        still_fraction=_still_fraction(block),
    )
    for sensor, _, _, unit in SENSORS:
        on_grid, report.bridged[sensor], why_not = _sensor_on_grid(block, times, keep, sensor)
        if why_not is not None:
            report.left_out[sensor] = why_not
            continue
        report.sensors[sensor] = sensor_spectrum(sensor, unit, on_grid, interval_s, segment)
    return report


def _sensor_on_grid(block: SampleBlock, times: np.ndarray, keep: np.ndarray, sensor: str):
    """(N, 3) readings of ``sensor`` interpolated onto the grid ``times`` (from the samples
    ``keep``), the share of the grid bridged, and why the sensor cannot be used (None if it can)."""
    _, values_name, valid_name, _ = next(entry for entry in SENSORS if entry[0] == sensor)
    values, valid = getattr(block, values_name)[keep], getattr(block, valid_name)[keep]
    good = valid & np.isfinite(values).all(axis=1)
    bridged = 1.0 - min(1.0, np.count_nonzero(good) / len(times))
    if not good.any():
        return None, bridged, "the log has no readings of it"
    if bridged > MAX_BRIDGED_FRACTION:
        return (
            None,
            bridged,
            (
                f"{100 * bridged:.0f} % of its readings are missing or invalid "
                f"(at most {100 * MAX_BRIDGED_FRACTION:.0f} % can be bridged)"
            ),
        )
    time_s = block.time_s[keep][good]
    return (
        np.column_stack([np.interp(times, time_s, values[good, i]) for i in range(3)]),
        bridged,
        None,
    )


@dataclass
class Spectrogram:
    """How one sensor's spectrum changes along the stretch: ``asd`` (T, F) in unit/√Hz, the
    three axes' power summed (the vector's), at segment centres ``time_s`` (T,) and ``freq_hz`` (F,)."""

    sensor: str
    unit: str
    time_s: np.ndarray
    freq_hz: np.ndarray
    asd: np.ndarray


SPECTROGRAM_COLUMNS = 128  # at least this many time steps, when the stretch is long enough


def spectrogram(block: SampleBlock, sensor: str, grid=None) -> Spectrogram:
    """The spectrogram of one sensor ("acc", "gyro" or "mag") over ``block``: Hann segments of a
    power-of-two length (64 samples at least), half overlapping, giving :data:`SPECTROGRAM_COLUMNS`
    to twice as many time steps (ValueError when the stretch or the sensor cannot give one).
    ``grid``: the stretch's even grid when already made (see :func:`spectrograms`)."""
    from scipy.signal import spectrogram as scipy_spectrogram

    unit = next(entry[3] for entry in SENSORS if entry[0] == sensor)
    times, keep, interval_s = grid or _even_grid(block)
    on_grid, _, why_not = _sensor_on_grid(block, times, keep, sensor)
    if why_not is not None:
        raise ValueError(f"{NAMES[sensor]}: {why_not}")
    segment = int(
        np.clip(1 << int(np.log2(max(2, 2 * len(times) // SPECTROGRAM_COLUMNS))), 64, MAX_SEGMENT)
    )
    segment = min(segment, 1 << int(np.log2(len(times))))
    freq, centres, psd = scipy_spectrogram(
        on_grid,
        fs=1.0 / interval_s,
        window="hann",
        nperseg=segment,
        noverlap=segment // 2,
        detrend="linear",
        scaling="density",
        axis=0,
    )
    # psd: (F, 3, T) → the vector's power, (T, F)
    return Spectrogram(sensor, unit, times[0] + centres, freq, np.sqrt(psd.sum(axis=1)).T)


def spectrograms(block: SampleBlock, sensors) -> dict:
    """sensor → :class:`Spectrogram` for each of ``sensors`` that can give one."""
    grid = _even_grid(block)  # once for all of them
    out = {}
    for sensor in sensors:
        try:
            out[sensor] = spectrogram(block, sensor, grid)
        except ValueError:
            continue
    return out


def spectra_and_spectrograms(block: SampleBlock) -> tuple[SpectrumReport, dict]:
    """:func:`spectrum_report` and the :func:`spectrograms` of the sensors it could use."""
    report = spectrum_report(block)
    return report, spectrograms(block, report.sensors)


def _still_fraction(block: SampleBlock) -> float:
    from imuscope.core.motion.zupt import ZuptParams, quiet_samples

    quiet = (
        quiet_samples(block.acc_g, block.gyro_dps, ZuptParams())
        & block.acc_valid
        & block.gyro_valid
    )
    return float(np.mean(quiet))


def sensor_spectrum(
    sensor: str, unit: str, values: np.ndarray, interval_s: float, segment: int
) -> SensorSpectrum:
    """ASD, floor and lines of one sensor's (N, 3) uniformly sampled ``values``."""
    from scipy.signal import welch

    freq, psd = welch(
        values,
        fs=1.0 / interval_s,
        window="hann",
        nperseg=segment,
        detrend="linear",
        scaling="density",
        axis=0,
    )
    asd = np.sqrt(psd)
    upper = freq >= freq[-1] / 2.0
    floor = np.median(asd[upper], axis=0)
    lines = {axis: find_lines(freq, psd[:, i]) for i, axis in enumerate("xyz")}
    return SensorSpectrum(sensor, unit, freq, asd, floor, lines)


def find_lines(freq_hz: np.ndarray, psd: np.ndarray) -> list[Line]:
    """The strongest lines of one axis's PSD (unit²/Hz), strongest first."""
    from scipy.ndimage import median_filter
    from scipy.signal import find_peaks

    df = float(freq_hz[1] - freq_hz[0])
    background = median_filter(psd, size=max(9, len(psd) // 16 | 1), mode="nearest")
    peaks, _ = find_peaks(psd, height=LINE_FACTOR * background)
    peaks = peaks[
        peaks > LINE_HALF_WIDTH_BINS
    ]  # the lowest bins hold what the detrend left of the motion
    lines = []
    for k in peaks:
        around = slice(k - LINE_HALF_WIDTH_BINS, min(len(psd), k + LINE_HALF_WIDTH_BINS + 1))
        power = float(np.sum(psd[around] - background[around]) * df)
        rms = float(np.sqrt(max(power, 0.0)))
        if rms >= MIN_LINE_RMS:
            lines.append(Line(_refined_freq(freq_hz, psd, k, df), rms))
    lines.sort(key=lambda line: line.rms, reverse=True)
    return lines[:MAX_LINES]


def _refined_freq(freq_hz: np.ndarray, psd: np.ndarray, k: int, df: float) -> float:
    """The peak between bins: a parabola through the log power of bins k−1, k, k+1 (a Hann
    window's main lobe is close to a Gaussian, i.e. a parabola in log)."""
    if k + 1 >= len(psd):
        return float(freq_hz[k])
    a, b, c = np.log(np.maximum(psd[k - 1 : k + 2], 1e-300))
    curvature = a - 2.0 * b + c
    shift = 0.5 * (a - c) / curvature if curvature < 0 else 0.0
    return float(freq_hz[k] + np.clip(shift, -0.5, 0.5) * df)


def _even_grid(block: SampleBlock) -> tuple[np.ndarray, np.ndarray, float]:
    """(grid times s, index of the samples with rising times, interval s): the grid runs at the
    median interval from the first sample to the last."""
    from imuscope.core.timebase import longest_silence

    if len(block) < MIN_SAMPLES:
        raise ValueError(
            f"too short: {len(block)} samples; a spectrum needs at least {MIN_SAMPLES}"
        )
    time_s = block.time_s
    keep = np.flatnonzero(
        np.concatenate([[True], np.diff(time_s) > 0])
    )  # repeated stamps add nothing
    steps = np.diff(time_s[keep])
    interval = float(np.median(steps)) if len(steps) else 0.0
    if not interval > 0:
        raise ValueError("the samples have no time steps")
    silence = longest_silence(time_s[keep], interval)
    if silence is not None:
        raise ValueError(
            f"a silence of {silence[0]:.3f} s after {silence[1]:.3f} s: the spectrum needs one "
            "unbroken stretch; take a stretch without it"
        )
    count = int(np.floor((time_s[keep][-1] - time_s[keep][0]) / interval + 1e-6)) + 1
    if count < MIN_SAMPLES:
        raise ValueError(f"too short: {count} samples; a spectrum needs at least {MIN_SAMPLES}")
    return time_s[keep][0] + interval * np.arange(count), keep, interval


# --- text and JSON ---------------------------------------------------------------------------
NAMES = {"acc": "accelerometer", "gyro": "gyroscope", "mag": "compass"}


def report_lines(report: SpectrumReport) -> list[str]:
    """The floors and lines as text, one line per sensor axis (what ``imuscope spectrum`` prints)."""
    lines = []
    for sensor, spectrum in report.sensors.items():
        unit = spectrum.unit
        lines.append(f"{NAMES[sensor]}:")
        for i, axis in enumerate("xyz"):
            found = ", ".join(
                f"{line.freq_hz:.3g} Hz {line.rms:.3g} {unit} rms" for line in spectrum.lines[axis]
            )
            lines.append(
                f"  {axis}: noise floor {spectrum.floor[i]:.3g} {unit}/√Hz; lines: {found or 'none'}"
            )
    if report.still_fraction < STILL_FOR_NOISE:
        lines.append(
            f"note: the board moves in {100 * (1 - report.still_fraction):.0f} % of the stretch, so the floors "
            "include motion; a still stretch gives the sensors' own noise"
        )
    for sensor, reason in report.left_out.items():
        lines.append(f"{NAMES[sensor]}: left out: {reason}")
    bridged = [
        f"{NAMES[sensor]} {100 * share:.1f} %"
        for sensor, share in report.bridged.items()
        if share >= 0.0005 and sensor in report.sensors
    ]
    if bridged:
        lines.append(f"bridged linearly (gaps, dropouts): {', '.join(bridged)}")
    return lines


def report_json(report: SpectrumReport, curves: bool = True) -> dict:
    out = {
        "samples": report.samples,
        "duration_s": report.duration_s,
        "sample_interval_s": report.sample_interval_s,
        "resolution_hz": report.resolution_hz,
        "left_out": dict(report.left_out),
        "bridged": dict(report.bridged),
        "still_fraction": report.still_fraction,
        "sensors": {},
    }
    for sensor, spectrum in report.sensors.items():
        entry = {
            "unit": spectrum.unit,
            "floor_per_sqrt_hz": dict(zip("xyz", spectrum.floor.tolist())),
            "lines": {
                axis: [{"freq_hz": line.freq_hz, "rms": line.rms} for line in found]
                for axis, found in spectrum.lines.items()
            },
        }
        if curves:
            entry["freq_hz"] = spectrum.freq_hz.tolist()
            entry["asd_per_sqrt_hz"] = {
                axis: spectrum.asd[:, i].tolist() for i, axis in enumerate("xyz")
            }
        out["sensors"][sensor] = entry
    return out
