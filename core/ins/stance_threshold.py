"""A zero-velocity detector's threshold chosen from the log itself, without truth.

The filter says, at each stance onset (the first sample a detector calls still), how fast it
thinks the foot is moving: its predicted velocity just before the zero-velocity update, the
innovation of that update. Both ways of getting the threshold wrong show up there:

- too low: stances are missed, the velocity error grows over two or more strides, and the next
  stance the detector does find starts at a large velocity;
- too high: the stance is declared while the foot still moves (heel strike, toe-off; a running
  foot's stance is never quiet), and the measured "zero" velocity is not zero.

So the threshold is the one whose mean squared onset innovation is smallest over a grid; among
thresholds within ``tolerance`` × that smallest value the largest is taken (more stance samples,
each a measurement). ``tolerance`` was chosen by leave-one-out cross-validation on the shared
PyShoe trials (benchmarks/bench_ins_cv.py, docs/dead-reckoning.md). Each grid point costs one
forward pass of the filter (~2 µs a sample compiled); on long logs the choice is made on the
first ``SELECTION_SPAN_S``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imuscope.core.ins.detectors import statistic
from imuscope.core.samples import GRAVITY_MPS2

THRESHOLD_GRIDS = {
    "shoe": np.geomspace(1.0e4, 1.0e7, 25),  # dimensionless GLRT (σ_a 0.01 m/s², σ_ω 0.1 °/s)
    "ared": np.geomspace(2.0, 200.0, 25),  # RMS angular rate, °/s
    "amvd": np.geomspace(0.003, 0.3, 25),  # RMS specific-force deviation, g
    "mbgtd": np.geomspace(0.01, 1.0, 25),  # specific-force cloud diameter, g
}
"""Thresholds tried per detector: three or two decades on a ratio of ~1.2–1.33, wide enough for a
slow walk (SHOE ~10⁴) and a sprint (~10⁶)."""
ONSET_TOLERANCE = 2.0
"""The largest threshold whose onset innovation is within this factor of the smallest is chosen
(more stance samples where the criterion cannot tell them apart). Chosen on all twelve PyShoe
trials among 1, 1.5, 2, 3; leave-one-out picks 1.5 or 2 in every fold (benchmarks/bench_ins_cv.py,
docs/dead-reckoning.md)."""
SELECTION_SPAN_S = 300.0
"""Longer logs are judged on their first this many seconds (the grid's cost grows with the log)."""
MIN_ONSETS = 4
"""Fewer stance onsets than this say nothing: such a threshold is not a candidate."""


@dataclass
class ThresholdChoice:
    """What :func:`choose_threshold` found: the detector ``kind``, its ``threshold``, the grid
    tried, the onset innovation of each (m²/s², inf: not a candidate) and the stance share of
    each (0–1)."""

    kind: str
    threshold: float
    grid: np.ndarray
    onset_innovation_m2ps2: np.ndarray
    stance_share: np.ndarray

    @property
    def best_innovation_m2ps2(self) -> float:
        return float(np.min(self.onset_innovation_m2ps2))

    def summary(self) -> str:
        at = int(np.argmin(np.abs(np.log(self.grid / self.threshold))))
        return (
            f"{self.kind} threshold {self.threshold:.3g} from the stance-onset velocities "
            f"({np.sqrt(self.onset_innovation_m2ps2[at]):.3f} m/s rms, {100 * self.stance_share[at]:.0f} % stance)"
        )


def onset_innovation(run, acc_mps2, dt_s, still) -> float:
    """Mean squared velocity (m²/s²) the filter ``run`` predicted at the stance onsets of ``still``
    (n,) bool, just before their zero-velocity update; inf with fewer than MIN_ONSETS onsets."""
    n = len(run)
    onset = np.flatnonzero(still[1:n] & ~still[: n - 1]) + 1
    if len(onset) < MIN_ONSETS:
        return float("inf")
    force = np.einsum("nij,nj->ni", run.rot[onset], acc_mps2[onset] - run.acc_bias[onset - 1])
    force[:, 2] -= GRAVITY_MPS2
    predicted = run.vel[onset - 1] + force * dt_s[onset, None]
    return float(np.mean(np.sum(predicted**2, axis=1)))


def choose_threshold(
    kind: str,
    acc_mps2,
    gyro_radps,
    dt_s,
    noise,
    window: int,
    start_attitude,
    grid=None,
    tolerance: float = ONSET_TOLERANCE,
) -> ThresholdChoice:
    """The threshold of detector ``kind`` for this log (module docstring).

    acc_mps2 (n, 3) m/s², gyro_radps (n, 3) rad/s, dt_s (n,) s (the first 0); noise: the
    filter's FilterNoise; window: the detector's window, samples; start_attitude(still) → (3, 3)
    the initial sensor→ENU rotation for a rest mask.
    """
    from imuscope.core.ins.filter import forward

    grid = np.asarray(THRESHOLD_GRIDS[kind] if grid is None else grid, dtype=float)
    acc, gyro, dt = (
        np.asarray(acc_mps2, float),
        np.asarray(gyro_radps, float),
        np.asarray(dt_s, float),
    )
    elapsed = np.cumsum(dt)
    span = int(np.searchsorted(elapsed, SELECTION_SPAN_S)) + 1
    acc, gyro, dt = acc[:span], gyro[:span], dt[:span]
    value = statistic(kind, acc, gyro, window)
    innovation = np.full(len(grid), np.inf)
    share = np.zeros(len(grid))
    for i, threshold in enumerate(grid):
        still = value < threshold
        share[i] = float(still.mean()) if len(still) else 0.0
        if not still.any() or still.all():
            continue
        run = forward(acc, gyro, dt, still, still, noise, start_attitude(still))
        if run.diverged_at is None:
            innovation[i] = onset_innovation(run, acc, dt, still)
    finite = np.isfinite(innovation)
    if not finite.any():
        return ThresholdChoice(kind, float(np.sqrt(grid[0] * grid[-1])), grid, innovation, share)
    return ThresholdChoice(kind, float(grid[_pick(innovation, tolerance)]), grid, innovation, share)


def _pick(innovation: np.ndarray, tolerance: float) -> int:
    """Index of the smallest innovation, moved up the grid while the next stays within
    ``tolerance`` × that smallest (a contiguous stretch: not across a bump)."""
    best = int(np.argmin(innovation))
    limit = tolerance * innovation[best]
    while best + 1 < len(innovation) and innovation[best + 1] <= limit:
        best += 1
    return best


def search_values(values: dict) -> dict:
    """The engine's parameter values for the threshold search: without the dynamic process noise.
    That noise lets every update pull harder in motion, which blurs the onset velocities the
    search compares (measured: the onset rule's ARMSE on the PyShoe trials 0.094 → 0.115 m with
    it); it is for the covariance of the final run."""
    return {**values, "acc_dynamic_noise_rts": 0.0, "gyro_dynamic_noise_rts": 0.0}


def choose_foot_threshold(
    inputs, profile=None, kind: str = "shoe", window_s: float = 0.025
) -> ThresholdChoice:
    """:func:`choose_threshold` for a foot-mounted log's cleaned EngineInputs, with the INS
    engine's default noise (the device profile's sensor noise) and its start attitude."""
    from imuscope.core.ins.engine import InsEngine
    from imuscope.core.ins.noise import filter_noise
    from imuscope.core.ins.parameters import INS_PARAMETERS

    time_s = np.asarray(inputs.time_s, float)
    steps = np.diff(time_s)
    interval = float(np.median(steps[steps > 0])) if np.any(steps > 0) else 0.005
    dt = np.asarray(inputs.dt_s, dtype=float).copy()
    dt[0] = 0.0
    noise = filter_noise(search_values({p.name: p.default for p in INS_PARAMETERS}), profile)
    acc = np.asarray(inputs.acc_mps2, float)
    window = max(1, int(round(window_s / interval)))
    return choose_threshold(
        kind,
        acc,
        np.asarray(inputs.gyro_radps, float),
        dt,
        noise,
        window,
        lambda still: InsEngine._start_attitude(acc[: len(still)], still, interval, None),
    )
