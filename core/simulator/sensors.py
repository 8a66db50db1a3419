"""The simulated 1056: ground truth → what the accelerometer, gyroscope and compass report.

Physics (exact before errors):
- accelerometer = specific force in the sensor frame, R⁻¹·(a − g) with g = (0, 0, −1 g) ENU,
  so a unit at rest reads +1 g on its up axis;
- gyroscope = body angular rate (closed form from the trajectory);
- compass = the world field rotated into the sensor frame *at t − delay*, then distorted by the
  soft-iron matrix and the hard-iron offset: m = S·R(t−d)⁻¹·B + h.

Randomness is drawn in fixed pages of samples from generators keyed by (seed, stream, page), so
any time range comes out identical whether it is generated in one call or in many.
"""

from __future__ import annotations

import numpy as np

from imuscope.core.frames import quat_rotate_inverse
from imuscope.core.samples import GRAVITY_MPS2, SampleBlock
from imuscope.core.simulator.errors import (
    ACC_COUNTS_PER_G,
    ACC_RANGE_G,
    GYRO_COUNTS_PER_DPS,
    GYRO_RANGE_DPS,
    MAG_COUNTS_PER_GAUSS,
    MAG_RANGE_GAUSS,
    ErrorModel,
    resolve_errors,
)
from imuscope.core.simulator.scenarios import build_trajectory

PAGE_SAMPLES = 4096
_STREAM_ACC, _STREAM_GYRO, _STREAM_MAG = 11, 12, 13


class _LazySequence:
    """Draws of one generator extended on demand: element j never depends on how it was asked for."""

    def __init__(self, seed_key, draw):
        self._rng = np.random.default_rng(seed_key)
        self._draw = draw  # draw(rng, count) -> array (count, ...)
        self._values = None

    def upto(self, count: int) -> np.ndarray:
        have = 0 if self._values is None else self._values.shape[0]
        if count > have:
            extra = self._draw(self._rng, max(count - have, 256))
            self._values = extra if self._values is None else np.concatenate([self._values, extra])
        return self._values[:count]


class Simulator:
    """A reproducible simulated 1056 running one scenario.

    sample_interval_ms: time between samples (the 1056 makes one every 4 ms; the report's
    experiments used 2, 10 and 20 ms, which the simulator can produce too).
    """

    def __init__(
        self,
        scenario: str = "mixed",
        seed: int = 0,
        sample_interval_ms: float = 4.0,
        errors: ErrorModel | None = None,
    ):
        if not sample_interval_ms > 0:
            raise ValueError(f"sample_interval_ms must be positive, got {sample_interval_ms}")
        self.scenario = scenario
        self.seed = int(seed)
        self.sample_interval_ms = float(sample_interval_ms)
        self.trajectory = build_trajectory(scenario)
        self.model = errors if errors is not None else ErrorModel()
        self.errors = resolve_errors(self.model, self.seed)
        self._bias_walk = _LazySequence(
            [self.seed, 21],
            lambda rng, n: rng.standard_normal((n, 3)) * self.model.gyro_bias_walk_dps_per_sqrt_s,
        )
        self._page_cache: dict[int, tuple[int, np.ndarray]] = {}
        self._dropout_phase = _LazySequence(
            [self.seed, 22], lambda rng, n: rng.uniform(0.0, 0.95, n)
        )

    @property
    def scenario_duration_s(self) -> float:
        return self.trajectory.duration_s

    # --- time ------------------------------------------------------------------------------
    def sample_range(self, start_s: float, stop_s: float) -> tuple[int, int]:
        """Indices [k0, k1) of the samples with start_s ≤ t < stop_s; sample k is at (k+1)·interval."""
        dt = self.sample_interval_ms / 1000.0
        k0 = max(0, int(np.ceil(start_s / dt - 1 - 1e-9)))
        k1 = max(k0, int(np.ceil(stop_s / dt - 1 - 1e-9)))
        return k0, k1

    def sample_times(self, k0: int, k1: int) -> np.ndarray:
        return (np.arange(k0, k1) + 1) * (self.sample_interval_ms / 1000.0)

    # --- generation ------------------------------------------------------------------------
    def generate(self, start_s: float, stop_s: float) -> SampleBlock:
        """Readings and ground truth of the samples made in start_s ≤ t < stop_s."""
        return self.generate_samples(*self.sample_range(start_s, stop_s))

    def generate_samples(self, k0: int, k1: int) -> SampleBlock:
        time_s = self.sample_times(k0, k1)
        truth = self.trajectory.evaluate(time_s)
        model, units = self.model, self.errors
        n = time_s.shape[0]

        gravity_enu_g = np.array([0.0, 0.0, 1.0])  # −g, in g: what the accelerometer feels at rest
        specific_force_g = quat_rotate_inverse(
            truth.quat, truth.acc_mps2 / GRAVITY_MPS2 + gravity_enu_g
        )
        acc = (
            specific_force_g * np.asarray(model.accel_gain, dtype=float)
            + units.accel_bias_g
            + self._noise(_STREAM_ACC, k0, k1) * model.accel_noise_g
        )

        gyro = (
            np.rad2deg(truth.body_rate_radps)
            + self._gyro_bias(time_s)
            + self._noise(_STREAM_GYRO, k0, k1) * model.gyro_noise_dps
        )

        if model.compass_delay_ms:
            delayed = self.trajectory.evaluate(time_s - model.compass_delay_ms / 1000.0).quat
        else:
            delayed = truth.quat
        field_sensor = quat_rotate_inverse(delayed, np.broadcast_to(units.field_enu_gauss, (n, 3)))
        mag = (
            field_sensor @ units.soft_iron.T
            + units.hard_iron_gauss
            + self._noise(_STREAM_MAG, k0, k1) * model.mag_noise_gauss
        )

        if model.quantisation:
            acc = np.round(acc * ACC_COUNTS_PER_G) / ACC_COUNTS_PER_G
            gyro = np.round(gyro * GYRO_COUNTS_PER_DPS) / GYRO_COUNTS_PER_DPS
            mag = np.round(mag * MAG_COUNTS_PER_GAUSS) / MAG_COUNTS_PER_GAUSS
        acc_valid = np.ones(n, bool)
        gyro_valid = np.ones(n, bool)
        mag_valid = np.ones(n, bool)
        if model.saturation:
            for values, limit, valid in (
                (acc, ACC_RANGE_G, acc_valid),
                (gyro, GYRO_RANGE_DPS, gyro_valid),
                (mag, MAG_RANGE_GAUSS, mag_valid),
            ):
                over = np.any(np.abs(values) > limit, axis=1)
                np.clip(values, -limit, limit, out=values)
                valid &= ~over
        if model.compass_dropouts:
            dropped = self._compass_dropped(time_s)
            mag[dropped] = np.nan
            mag_valid &= ~dropped
        return SampleBlock(
            time_s=time_s,
            acc_g=acc,
            gyro_dps=gyro,
            mag_gauss=mag,
            acc_valid=acc_valid,
            gyro_valid=gyro_valid,
            mag_valid=mag_valid,
            true_quat=truth.quat,
            true_pos_m=truth.pos_m,
            moving=truth.moving,
        )

    # --- error terms -----------------------------------------------------------------------
    def _noise(self, stream: int, k0: int, k1: int) -> np.ndarray:
        """Unit white noise (k1 − k0, 3), identical for a sample however the range is split."""
        if k1 <= k0:
            return np.zeros((0, 3))
        first, last = k0 // PAGE_SAMPLES, (k1 - 1) // PAGE_SAMPLES
        pages = [self._noise_page(stream, p) for p in range(first, last + 1)]
        joined = np.concatenate(pages)
        offset = k0 - first * PAGE_SAMPLES
        return joined[offset : offset + (k1 - k0)]

    def _noise_page(self, stream: int, page: int) -> np.ndarray:
        # a live device asks for a few samples at a time: keep the page it is reading from
        cached = self._page_cache.get(stream)
        if cached is None or cached[0] != page:
            cached = (
                page,
                np.random.default_rng([self.seed, stream, page]).standard_normal((PAGE_SAMPLES, 3)),
            )
            self._page_cache[stream] = cached
        return cached[1]

    def _gyro_bias(self, time_s: np.ndarray) -> np.ndarray:
        """Constant bias + linear drift + random walk (knots each second, linearly interpolated)."""
        bias = self.errors.gyro_bias_dps + np.outer(time_s, self.errors.gyro_drift_dps_per_s2)
        if self.model.gyro_bias_walk_dps_per_sqrt_s and time_s.size:
            knots = int(np.ceil(time_s[-1])) + 2
            walk = np.vstack([np.zeros((1, 3)), np.cumsum(self._bias_walk.upto(knots), axis=0)])
            grid = np.arange(walk.shape[0], dtype=float)
            bias = bias + np.column_stack([np.interp(time_s, grid, walk[:, i]) for i in range(3)])
        return bias

    def _compass_dropped(self, time_s: np.ndarray) -> np.ndarray:
        """True where the compass recalibrates itself: ~28 ms at a random phase of each second."""
        if not time_s.size:
            return np.zeros(0, bool)
        second = np.floor(time_s).astype(int)
        phase = self._dropout_phase.upto(int(second[-1]) + 1)[second]
        into = time_s - second
        return (into >= phase) & (into < phase + self.model.compass_dropout_ms / 1000.0)


def simulate(
    scenario: str = "mixed",
    duration_s: float | None = None,
    seed: int = 0,
    sample_interval_ms: float = 4.0,
    errors: ErrorModel | None = None,
) -> SampleBlock:
    """Readings of a whole run: one pass of the scenario when duration_s is None."""
    simulator = Simulator(scenario, seed, sample_interval_ms, errors)
    stop = simulator.scenario_duration_s if duration_s is None else duration_s
    # include the sample exactly at the end time
    return simulator.generate(0.0, stop + 1e-9)
