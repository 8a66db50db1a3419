"""Allan deviation of a still recording, and the noise figures it gives (IEEE Std 952 reading).

The overlapping Allan deviation comes from ``allantools`` (``oadev``, rate data); this module picks
the cluster times, runs it per axis, and reads the figures off the curve:

- **white noise** N (the −½ slope at short τ): σ(τ) = N / √τ, so N = σ·√τ there. For a gyro,
  N in °/s/√Hz = °/√s, quoted as angle random walk in °/√h (× 60); for an accelerometer,
  N in g/√Hz, quoted as velocity random walk in m/s/√h (× 9.80665 × 60).
- **bias instability** B: the curve's minimum (the flat part) divided by √(2 ln 2 / π) ≈ 0.664,
  with the τ where it is reached; gyro in °/h, accelerometer in µg.
- **rate random walk** K (the +½ slope at long τ, when the recording is long enough to show it:
  the curve ends ≥ 1.3 × above its floor): σ(τ) = K·√(τ/3), the median of σ·√(3/τ) from twice
  the floor's τ on. One recording is one realisation of a random walk: expect ±30 %.

Only a still board gives meaningful figures: motion is not noise. :func:`allan_report` says how
much of the recording the stationary detector calls still.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from imuscope.core.files.jsonio import json_safe
from imuscope.core.samples import SampleBlock
from imuscope.core.timebase import longest_silence

POINTS_PER_DECADE = 12
MIN_CLUSTERS = 9  # the longest τ keeps at least this many independent clusters (N / m)
BIAS_INSTABILITY_FACTOR = float(np.sqrt(2.0 * np.log(2.0) / np.pi))  # 0.664
WHITE_SLOPE_LIMIT = -0.35  # points steeper than this (towards −½) count as white noise
RANDOM_WALK_RISE = (
    1.3  # the curve must end this many times above its floor to show rate random walk
)
G_MPS2 = 9.80665
MIN_LENGTH_S = 20.0  # white noise needs a few decades of τ below a ninth of the stretch
MIN_STILL_FRACTION = 0.95
LONG_ENOUGH_S = 600.0  # below this the bias-instability floor is seldom reached


@dataclass
class AllanCurve:
    """Allan deviation of one sensor's axes: ``tau_s`` (M,), ``adev`` (M, 3) in the sensor's unit."""

    tau_s: np.ndarray
    adev: np.ndarray
    unit: str  # "°/s" or "g"


@dataclass
class AxisNoise:
    white: float  # N, unit/√Hz (σ·√τ on the −½ slope); NaN when the curve shows none
    bias_instability: float  # B, unit (min σ / 0.664)
    bias_instability_tau_s: float
    rate_random_walk: float  # K, unit·√Hz (σ·√(3/τ) on the +½ slope); NaN when not reached
    floor_reached: bool  # False: the minimum is at the longest τ, so B is only an upper bound


@dataclass
class SensorNoise:
    sensor: str  # "gyro" or "acc"
    unit: str
    axes: dict = field(default_factory=dict)  # "x" → AxisNoise

    def quoted(self) -> dict[str, dict[str, float]]:
        """The figures in the units data sheets quote: gyro ARW °/√h and bias instability °/h;
        accelerometer VRW m/s/√h and bias instability µg."""
        out = {}
        for axis, noise in self.axes.items():
            if self.sensor == "gyro":
                out[axis] = {
                    "arw_deg_per_sqrt_h": noise.white * 60.0,
                    "bias_instability_deg_per_h": noise.bias_instability * 3600.0,
                    "bias_instability_tau_s": noise.bias_instability_tau_s,
                }
            else:
                out[axis] = {
                    "vrw_mps_per_sqrt_h": noise.white * G_MPS2 * 60.0,
                    "bias_instability_ug": noise.bias_instability * 1e6,
                    "bias_instability_tau_s": noise.bias_instability_tau_s,
                }
        return out


def cluster_taus(
    samples: int, sample_interval_s: float, points_per_decade: int = POINTS_PER_DECADE
) -> np.ndarray:
    """Log-spaced cluster times (whole samples each), from one sample to N / MIN_CLUSTERS."""
    longest = max(samples // MIN_CLUSTERS, 1)
    decades = np.log10(longest)
    m = np.unique(
        np.round(np.logspace(0.0, decades, max(int(decades * points_per_decade) + 1, 2))).astype(
            int
        )
    )
    return m * sample_interval_s


def allan_deviation(values: np.ndarray, sample_interval_s: float, unit: str) -> AllanCurve:
    """Overlapping Allan deviation of each column of ``values`` (N, 3), sampled every
    ``sample_interval_s``. NaN samples (a dropout) are not allowed: pass a stretch without."""
    import allantools  # imported here: the app starts without it

    values = np.asarray(values, dtype=float)
    if values.ndim != 2 or len(values) < 3 * MIN_CLUSTERS:
        raise ValueError(
            f"an Allan deviation needs at least {3 * MIN_CLUSTERS} samples, got {len(values)}"
        )
    if not np.isfinite(values).all():
        raise ValueError("the readings have gaps (NaN); take a stretch without")
    rate_hz = 1.0 / sample_interval_s
    taus = cluster_taus(len(values), sample_interval_s)
    columns, tau_out = [], None
    for column in values.T:
        tau_out, adev, _, _ = allantools.oadev(column, rate=rate_hz, data_type="freq", taus=taus)
        columns.append(adev)
    return AllanCurve(np.asarray(tau_out, dtype=float), np.column_stack(columns), unit)


def _axis_noise(tau_s: np.ndarray, adev: np.ndarray) -> AxisNoise:
    log_tau, log_sigma = np.log10(tau_s), np.log10(np.maximum(adev, 1e-300))
    slope = np.gradient(log_sigma, log_tau) if len(tau_s) > 1 else np.zeros(len(tau_s))
    # white noise: the leading points on the −½ slope (the short-τ end)
    lead = 0
    while lead < len(slope) and slope[lead] < WHITE_SLOPE_LIMIT:
        lead += 1
    white = float(np.median(adev[:lead] * np.sqrt(tau_s[:lead]))) if lead >= 2 else float("nan")
    lowest = int(np.argmin(adev))
    # rate random walk: a clear upturn after the floor, read from twice the floor's τ on (few
    # clusters make the long end noisy, so a median rather than a fit)
    tail = np.flatnonzero(tau_s >= 2.0 * tau_s[lowest])
    rises = adev[-1] >= RANDOM_WALK_RISE * adev[lowest]
    walk = (
        float(np.median(adev[tail] * np.sqrt(3.0 / tau_s[tail])))
        if rises and len(tail) >= 2
        else float("nan")
    )
    return AxisNoise(
        white,
        float(adev[lowest] / BIAS_INSTABILITY_FACTOR),
        float(tau_s[lowest]),
        walk,
        lowest < len(adev) - 1,
    )


def noise_figures(curve: AllanCurve, sensor: str) -> SensorNoise:
    """The figures read off ``curve`` for each axis (see the module)."""
    return SensorNoise(
        sensor,
        curve.unit,
        {axis: _axis_noise(curve.tau_s, curve.adev[:, i]) for i, axis in enumerate("xyz")},
    )


def allan_report(block: SampleBlock, still_fraction: float | None = None) -> dict:
    """Curves and figures for the gyroscope and the accelerometer of ``block`` (the samples with
    both readings valid; the sample interval from the median Δt). ``still_fraction``: the share
    of samples the stationary detector calls still, passed through for the caller to judge."""
    valid = block.gyro_valid & block.acc_valid
    if not valid.all():
        block = block.take(np.flatnonzero(valid))
    dt = np.diff(block.time_s)
    dt = dt[dt > 0]
    if not len(dt):
        raise ValueError("the log has no time steps")
    interval = float(np.median(dt))
    report = {
        "samples": len(block),
        "duration_s": float(block.time_s[-1] - block.time_s[0]),
        "sample_interval_s": interval,
        "still_fraction": still_fraction,
        "silence": longest_silence(block.time_s, interval),
        "curves": {},
        "figures": {},
    }
    for sensor, values, unit in (("gyro", block.gyro_dps, "°/s"), ("acc", block.acc_g, "g")):
        curve = allan_deviation(values, interval, unit)
        report["curves"][sensor] = curve
        report["figures"][sensor] = noise_figures(curve, sensor)
    return report


def still_allan_report(block: SampleBlock) -> dict:
    """:func:`allan_report` with the share of samples the (hand-held) stationary detector calls
    still, and ``reason``: why the stretch cannot give noise figures (None when it can)."""
    from imuscope.core.motion.zupt import ZuptParams, quiet_samples

    still = (
        quiet_samples(block.acc_g, block.gyro_dps, ZuptParams())
        & block.acc_valid
        & block.gyro_valid
    )
    report = allan_report(block, still_fraction=float(np.mean(still)) if len(block) else 0.0)
    report["reason"] = _refusal(report)
    return report


def _refusal(report: dict) -> str | None:
    if report["still_fraction"] < MIN_STILL_FRACTION:
        return (
            f"the board moves in {100 * (1 - report['still_fraction']):.0f} % of the samples; "
            "an Allan deviation needs it still (take a still stretch: --start-s / --stop-s, or a range in the app)"
        )
    if report["silence"] is not None:
        length_s, after_s = report["silence"]
        return (
            f"a silence of {length_s:.3f} s after {after_s:.3f} s: the Allan deviation needs one unbroken "
            "stretch (take one without it: --start-s / --stop-s, or a range in the app)"
        )
    length_s = report["samples"] * report["sample_interval_s"]  # 5000 samples at 4 ms: 20 s
    if length_s < MIN_LENGTH_S - 1e-9:
        return f"too short: {length_s:.1f} s; record at least {MIN_LENGTH_S:.0f} s with the board still"
    return None


def figure_lines(report: dict) -> list[str]:
    """The figures as text lines, one per sensor axis (what ``imuscope noise`` prints)."""
    names = {
        "gyro": (
            "gyroscope",
            "angle random walk",
            "°/√h",
            "arw_deg_per_sqrt_h",
            "°/h",
            "bias_instability_deg_per_h",
        ),
        "acc": (
            "accelerometer",
            "velocity random walk",
            "m/s/√h",
            "vrw_mps_per_sqrt_h",
            "µg",
            "bias_instability_ug",
        ),
    }
    lines = []
    for sensor, figures in report["figures"].items():
        title, walk_name, walk_unit, walk_key, bias_unit, bias_key = names[sensor]
        lines.append(f"{title}:")
        for axis, values in figures.quoted().items():
            noise = figures.axes[axis]
            bound = "" if noise.floor_reached else "≤ "
            walk = (
                f", rate random walk {noise.rate_random_walk:.3g} {figures.unit}·√Hz"
                if np.isfinite(noise.rate_random_walk)
                else ""
            )
            lines.append(
                f"  {axis}: {walk_name} {values[walk_key]:.4g} {walk_unit} ({noise.white:.3g} {figures.unit}/√Hz), "
                f"bias instability {bound}{values[bias_key]:.3g} {bias_unit} at τ = "
                f"{noise.bias_instability_tau_s:.3g} s{walk}"
            )
    if report["duration_s"] < LONG_ENOUGH_S:
        lines.append(
            f"note: bias instability needs ≳ {LONG_ENOUGH_S / 60:.0f} min still; "
            "'≤' marks a curve that had not reached its floor"
        )
    return lines


def report_json(report: dict) -> dict:
    """``allan_report``'s result as plain JSON types (curves as lists, a figure the curve does
    not show as null)."""
    return json_safe(
        {
            **{
                key: report.get(key)
                for key in ("samples", "duration_s", "sample_interval_s", "still_fraction")
            },
            "curves": {
                sensor: {
                    "tau_s": curve.tau_s.tolist(),
                    "adev": curve.adev.tolist(),
                    "unit": curve.unit,
                }
                for sensor, curve in report["curves"].items()
            },
            "figures": {
                sensor: {
                    "raw": {axis: asdict(noise) for axis, noise in figures.axes.items()},
                    "quoted": figures.quoted(),
                }
                for sensor, figures in report["figures"].items()
            },
        }
    )
