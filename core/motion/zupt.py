"""Zero-velocity updates: a stationary detector, and velocity corrections built on it.

Detector: a sample is *quiet* when the specific-force magnitude is within ``acc_tolerance_g`` of
1 g and the angular-rate magnitude is below ``gyro_threshold_dps``; the device is *stationary*
once ``window_s`` of consecutive quiet samples have been seen. The same causal rule is used
offline: marking a whole quiet run from its first sample (a non-causal variant we tried) scored
worse on x-io's walk, because the first quiet samples after a heel strike still carry motion.

- Live (causal): velocity is reset to zero on every stationary sample (:class:`CausalZupt`).
- Offline: additionally, the velocity accumulated over each motion segment (between two stance
  phases) is removed retrospectively by subtracting its linear drift, so each segment ends at
  zero velocity (:func:`offline_zupt_velocity`).
At rest velocity is exactly 0, so position cannot creep.

Thresholds come from the profile's ``zupt`` dict; defaults suit hand-held and foot-mounted use of
the 1056 (accelerometer noise 0.28 mg, gyro noise ~0.1 °/s: the thresholds are far above noise
and below walking/handling motion).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from imuscope.core.params import (
    Parameter,
    changed_values,
    parse_settings,
    settings_of,
    spec_text,
    split_spec,
    sweep_combinations,
    usable_values,
)
from imuscope.core.calibration.apply import normalize_profile


@dataclass
class ZuptParams:
    window_s: float = 0.1
    """Quiet time needed before the device counts as stationary, s."""
    acc_tolerance_g: float = 0.03
    """Allowed deviation of |specific force| from 1 g while stationary, g."""
    gyro_threshold_dps: float = 8.0
    """Largest |angular rate| while stationary, °/s."""

    @classmethod
    def from_profile(cls, profile) -> "ZuptParams":
        """Thresholds from the profile's ``zupt`` dict: an optional ``preset`` ("hand", the
        default, or "foot") and any field overriding it."""
        given = normalize_profile(profile).get("zupt", {})
        base = ZUPT_PRESETS.get(str(given.get("preset", "hand")), ZUPT_PRESETS["hand"])
        known = {k: float(v) for k, v in given.items() if k in cls.__dataclass_fields__}
        return cls(**{**base.to_dict(), **known})

    def to_dict(self) -> dict:
        return asdict(self)


ZUPT_PRESETS = {
    "hand": ZuptParams(),
    # a foot-mounted unit: stance phases still show up to ~60 °/s and ±0.1 g (x-io's gait walk)
    "foot": ZuptParams(window_s=0.05, acc_tolerance_g=0.1, gyro_threshold_dps=60.0),
}


DETECTOR_PARAMETERS = (
    Parameter(
        "window_s", 0.1, "s", "quiet time needed before the board counts as still", 0.004, 10.0
    ),
    Parameter(
        "acc_tolerance_g",
        0.03,
        "g",
        "largest deviation of the measured |acceleration| from 1 g while still",
        0.001,
        1.0,
    ),
    Parameter("gyro_threshold_dps", 8.0, "°/s", "largest |angular rate| while still", 0.05, 500.0),
)
"""The detector's thresholds as a user may set them, with the hand-held preset's defaults."""


LITERATURE_DETECTORS = {
    # name → (its parameters, with the defaults chosen by leave-one-out cross-validation over the
    # shared foot-mounted trials: docs/dead-reckoning.md); imuscope.core.ins.detectors has the statistics
    "shoe": (
        Parameter(
            "window_s",
            0.025,
            "s",
            "length of the centred window the statistic is taken over",
            0.004,
            2.0,
        ),
        Parameter(
            "shoe_threshold",
            1.0e5,
            "",
            "SHOE's GLRT statistic (σ_a = 0.01 m/s², σ_ω = 0.1 °/s) below which "
            "the foot stands still",
            1.0,
            1.0e12,
        ),
    ),
    "ared": (
        Parameter(
            "window_s",
            0.025,
            "s",
            "length of the centred window the statistic is taken over",
            0.004,
            2.0,
        ),
        Parameter(
            "ared_threshold_dps",
            20.0,
            "°/s",
            "RMS angular rate below which the board stands still",
            0.01,
            500.0,
        ),
    ),
    "amvd": (
        Parameter(
            "window_s",
            0.025,
            "s",
            "length of the centred window the statistic is taken over",
            0.004,
            2.0,
        ),
        Parameter(
            "amvd_threshold_g",
            0.02,
            "g",
            "RMS deviation of the specific force from its window mean below "
            "which the board stands still",
            1e-5,
            2.0,
        ),
    ),
    "mbgtd": (
        Parameter(
            "window_s",
            0.025,
            "s",
            "length of the centred window the statistic is taken over",
            0.004,
            2.0,
        ),
        Parameter(
            "mbgtd_threshold_g",
            0.06,
            "g",
            "largest distance between two specific forces of the window "
            "below which the board stands still",
            1e-5,
            4.0,
        ),
    ),
    # the log is classified and the detector and its threshold chosen for it (imuscope.core.ins.auto)
    "auto": (),
}
"""Zero-velocity detectors beyond the threshold presets, for the INS engine (``--zupt-preset shoe``)."""

DETECTOR_NAMES = (*ZUPT_PRESETS, *LITERATURE_DETECTORS)


def detector_parameters(preset: str) -> tuple[Parameter, ...]:
    """The parameters of detector ``preset``: :data:`DETECTOR_PARAMETERS` with a threshold
    preset's values as their defaults, or a literature detector's own."""
    if preset in LITERATURE_DETECTORS:
        return LITERATURE_DETECTORS[preset]
    values = ZUPT_PRESETS[preset].to_dict()
    return tuple(p.with_default(values[p.name]) for p in DETECTOR_PARAMETERS)


def parse_detector_spec(spec: str) -> tuple[str, dict]:
    """("foot", {"gyro_threshold_dps": 40.0}) from ``"foot:gyro_threshold_dps=40"``; a plain
    preset has no values. Unknown preset or threshold, or a value out of range → ValueError."""
    preset, settings = split_spec(spec)
    if preset not in DETECTOR_NAMES:
        raise ValueError(
            f"unknown ZUPT preset {preset!r}; expected one of {', '.join(DETECTOR_NAMES)}"
        )
    values = parse_settings(detector_parameters(preset), settings, f"the {preset} detector")
    return preset, changed_values(detector_parameters(preset), values)


def detector_spec(preset: str, values: dict | None = None) -> str:
    """The canonical detector spec: the preset, then the thresholds that differ from it."""
    return spec_text(preset, detector_parameters(preset), values or {})


def detector_spec_for(preset: str, params_by_preset: dict | None) -> str:
    """The spec of ``preset`` with the thresholds ``params_by_preset`` (preset → {threshold:
    value}, from settings or a setup file) holds for it, those that fit; the preset's name when none."""
    values = usable_values(detector_parameters(preset), (params_by_preset or {}).get(preset) or {})
    return detector_spec(preset, values)


def detector_sweep(base: str | None, sweeps) -> list[str | None]:
    """Detector specs for every combination of ``sweeps`` ("gyro_threshold_dps=4,8,16" each)
    over ``base`` (a preset or spec; None: the hand-held preset, or the literature detector
    whose parameter is swept), each once; [None] without sweeps (the profile's own detector)."""
    if not sweeps:
        return [None]
    if base is None:
        swept = {str(sweep).partition("=")[0].strip() for sweep in sweeps}
        base = next(
            (
                name
                for name, params in LITERATURE_DETECTORS.items()
                if swept & {p.name for p in params} - {"window_s"}
            ),
            "hand",
        )
    preset, values = parse_detector_spec(base)
    specs: list[str | None] = []
    for combo in sweep_combinations(values, sweeps):
        spec = detector_spec(*parse_detector_spec(f"{preset}:{settings_of(combo)}"))
        if spec not in specs:
            specs.append(spec)
    return specs


def is_detector_parameter(name: str) -> bool:
    """True for a threshold of a stationary detector (what a ``--sweep`` of it names)."""
    names = {p.name for p in DETECTOR_PARAMETERS}
    for params in LITERATURE_DETECTORS.values():
        names |= {p.name for p in params}
    return name in names


def zupt_preset(profile) -> str:
    """Name of the threshold preset a profile asks for ("hand" unless its ``zupt`` dict says
    otherwise; a literature detector or ``auto`` counts as "hand" for the threshold pipeline)."""
    name = str(normalize_profile(profile).get("zupt", {}).get("preset", "hand"))
    return name if name in ZUPT_PRESETS else "hand"


def requested_detector(profile) -> str | None:
    """The detector spec the profile asks for explicitly ("shoe:shoe_threshold=3e5", "foot"…),
    or None when it names none (the INS engine then classifies the log: ``auto``)."""
    given = normalize_profile(profile).get("zupt", {})
    name = given.get("preset")
    if name is None or str(name) not in DETECTOR_NAMES:
        return None
    values = usable_values(
        detector_parameters(str(name)), {k: v for k, v in given.items() if k != "preset"}
    )
    return detector_spec(str(name), values)


def with_zupt_preset(profile, preset: str) -> dict:
    """A copy of ``profile`` (None: empty) whose detector is ``preset``'s — a name ("foot") or a
    spec with thresholds of its own ("foot:gyro_threshold_dps=40") — in place of any thresholds
    the profile sets (a device profile always carries the hand-held ones, so merging would leave
    a chosen preset without effect)."""
    name, values = parse_detector_spec(preset)
    profile = dict(profile or {})
    profile["zupt"] = {"preset": name, **values}
    return profile


def quiet_samples(acc_g: np.ndarray, gyro_dps: np.ndarray, params: ZuptParams) -> np.ndarray:
    """(N,) bool: |‖acc‖ − 1 g| < tolerance and ‖gyro‖ < threshold, per sample."""
    # compared as squares: no square root per sample
    acc2 = np.einsum("ij,ij->i", acc_g, acc_g)
    gyro2 = np.einsum("ij,ij->i", gyro_dps, gyro_dps)
    low, high = (1.0 - params.acc_tolerance_g) ** 2, (1.0 + params.acc_tolerance_g) ** 2
    quiet = gyro2 < params.gyro_threshold_dps**2
    quiet &= acc2 > low
    quiet &= acc2 < high
    return quiet


def detector_ratios(
    acc_g: np.ndarray, gyro_dps: np.ndarray, params: ZuptParams
) -> tuple[np.ndarray, np.ndarray]:
    """What :func:`quiet_samples` compares, as multiples of its thresholds (for plots):
    |‖acc‖ − 1 g| / acc_tolerance_g and ‖gyro‖ / gyro_threshold_dps. A sample is quiet exactly
    when both are below 1 (NaN rows give NaN)."""
    acc_ratio = np.abs(np.linalg.norm(acc_g, axis=1) - 1.0) / params.acc_tolerance_g
    gyro_ratio = np.linalg.norm(gyro_dps, axis=1) / params.gyro_threshold_dps
    return acc_ratio, gyro_ratio


def _run_lengths(quiet: np.ndarray, carry: int) -> np.ndarray:
    """Length of the quiet run ending at each sample (0 where not quiet), continuing ``carry``."""
    n = len(quiet)
    idx = np.arange(n)
    last_break = np.where(quiet, -1, idx)
    np.maximum.accumulate(last_break, out=last_break)
    run = np.subtract(idx, last_break, out=idx)  # 0 on a loud sample: it is its own last break
    if carry:  # the run that started in an earlier block continues its count
        first_break = int(np.argmin(quiet)) if not quiet.all() else n
        run[:first_break] += carry
    return run


class StationaryDetector:
    """Causal detector over blocks. ``detect(acc_g, gyro_dps, dt_s) -> (N,) bool``."""

    def __init__(self, params: ZuptParams | None = None, sample_interval_s: float | None = None):
        self.params = params or ZuptParams()
        self.window_samples = (
            None
            if sample_interval_s is None
            else max(1, int(round(self.params.window_s / sample_interval_s)))
        )
        self.run = 0

    def detect(self, acc_g, gyro_dps, sample_interval_s: float) -> np.ndarray:
        if self.window_samples is None:
            self.window_samples = max(1, int(round(self.params.window_s / sample_interval_s)))
        if len(acc_g) == 0:
            return np.zeros(0, bool)
        run = _run_lengths(quiet_samples(acc_g, gyro_dps, self.params), self.run)
        self.run = int(run[-1])
        return run >= self.window_samples

    def get_state(self):
        return {"run": self.run, "window_samples": self.window_samples}

    def set_state(self, state):
        self.run = int(state["run"])
        self.window_samples = state["window_samples"]


class CausalZupt:
    """Velocity by the trapezoid rule, reset to zero on stationary samples (live, causal)."""

    def __init__(self):
        self.velocity = np.zeros(3)
        self.last_acc: np.ndarray | None = None

    def velocity_from(self, lin_acc_mps2, dt_s, stationary) -> np.ndarray:
        n = len(lin_acc_mps2)
        if n == 0:
            return np.zeros((0, 3))
        from imuscope.core.motion.integration import trapezoid_increments_3n

        moving = ~np.asarray(stationary, bool)
        # a stationary sample adds nothing: its Δt is zeroed (an (N,) product, not a (3, N) one)
        inc = trapezoid_increments_3n(
            np.ascontiguousarray(np.asarray(lin_acc_mps2, dtype=float).T),
            np.asarray(dt_s, dtype=float) * moving,
            self.last_acc,
        )
        total = np.cumsum(inc, axis=1, out=inc)
        # velocity = integral since the last reset (or since the block start, plus the carried velocity)
        last_reset = np.where(moving, -1, np.arange(n))
        np.maximum.accumulate(last_reset, out=last_reset)
        base = np.take(total, np.maximum(last_reset, 0), axis=1)
        if last_reset[0] < 0:
            before = last_reset < 0
            base[:, before] = -self.velocity[:, None]
        # (a stationary sample is its own last reset: total - base is exactly 0 there)
        velocity = np.subtract(total, base, out=base).T
        self.velocity = velocity[-1].copy()
        self.last_acc = np.asarray(lin_acc_mps2[-1], dtype=float).copy()
        return velocity

    def get_state(self):
        return {
            "velocity": self.velocity.tolist(),
            "last_acc": None if self.last_acc is None else self.last_acc.tolist(),
        }

    def set_state(self, state):
        self.velocity = np.asarray(state["velocity"], dtype=float)
        self.last_acc = (
            None if state["last_acc"] is None else np.asarray(state["last_acc"], dtype=float)
        )


def offline_zupt_velocity(
    lin_acc_mps2, time_s, dt_s, stationary, causal_velocity=None
) -> np.ndarray:
    """Velocity (N, 3) with resets at rest and each motion segment's drift removed linearly.

    A segment that runs to the end of the recording (no stance after it) keeps its plain
    integral: there is no zero-velocity instant to anchor it. ``causal_velocity``: the causal
    velocity with those resets when already computed (it is then corrected in place).
    """
    velocity = (
        CausalZupt().velocity_from(lin_acc_mps2, dt_s, stationary)
        if causal_velocity is None
        else causal_velocity
    )
    n = len(velocity)
    moving = ~np.asarray(stationary, bool)
    if n == 0 or not moving.any() or not (~moving).any():
        return velocity
    padded = np.concatenate([[False], moving, [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    for start, stop in zip(edges[0::2], edges[1::2]):
        if stop >= n:
            continue  # ends in motion: nothing to anchor the end
        # The stance sample at `stop` has v = 0; without the reset it would have been v_end.
        t0 = time_s[start - 1] if start > 0 else time_s[start]
        t1 = time_s[stop]
        inc_last = 0.5 * (lin_acc_mps2[stop - 1] + lin_acc_mps2[stop]) * dt_s[stop]
        v_end = velocity[stop - 1] + inc_last
        span = max(t1 - t0, 1e-12)
        fraction = (time_s[start:stop] - t0) / span
        velocity[start:stop] -= fraction[:, None] * v_end
    return velocity
