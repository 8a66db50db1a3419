"""Recognising a foot-mounted walk in a log, so the app and ``process`` can suggest the ``foot``
zero-velocity preset when the hand-held detector misses the stance phases.

A stride, as seen by a sensor on the foot: the foot-preset detector (imuscope.core.motion.zupt) marks a stance,
then 0.3–2 s of motion in which the angular rate passes ``STRIDE_GYRO_DPS`` (the swing) and the
specific force passes ``STRIDE_ACC_G`` (the heel strike), then the next stance. A walk is at least
``MIN_STRIDES`` such strides at a steady cadence (stride periods within ``MAX_CADENCE_CV`` of
their mean). Measured on the shared recordings (``tests/core/motion/test_gait.py``): x-io's foot-mounted
walk has 16 strides at a 5 % spread; no BROAD trial (hand-held rotation, translation, tapping,
magnets) has more than 7, and its tapping is irregular; a hand-carried unit never reaches 2 g
with 200 °/s in one motion phase.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imuscope.core.fusion.inputs import nominal_interval_s
from imuscope.core.motion.zupt import ZUPT_PRESETS, StationaryDetector, ZuptParams, zupt_preset

STRIDE_SECONDS = (0.3, 2.0)
"""Duration of one stride's motion phase, between two stances, s."""
STRIDE_GYRO_DPS = 200.0
"""Peak |angular rate| of the swing, °/s (a walking foot turns at 300–600 °/s)."""
STRIDE_ACC_G = 2.0
"""Peak |specific force| of the heel strike, g."""
MIN_STRIDES = 8
MAX_CADENCE_CV = 0.25
"""Largest spread (standard deviation / mean) of the stride periods that still counts as walking."""
MAX_STRIDE_PERIOD_S = 3.0
"""Stride periods longer than this are pauses, not part of the cadence."""
GAIT_PERIOD_SPREAD = 0.2
GAIT_STEADY_SHARE = 0.7
"""For the gait figures, a walk has this share of its stride periods within GAIT_PERIOD_SPREAD of
their median (x-io's walk: all of them; the simulated walk with a turn and a pause: 15 of 17; a
random rhythm of 0.4–2.5 s, as tapping: about a quarter)."""


@dataclass(frozen=True)
class Strides:
    """The strides found in a log: motion-phase start and end times, s."""

    start_s: np.ndarray
    end_s: np.ndarray

    def __len__(self) -> int:
        return int(self.start_s.shape[0])

    @classmethod
    def none(cls) -> "Strides":
        return cls(np.zeros(0), np.zeros(0))

    @property
    def cadence_cv(self) -> float:
        """Spread of the stride periods (NaN with fewer than three strides in a row)."""
        periods = np.diff(self.start_s)
        periods = periods[periods < MAX_STRIDE_PERIOD_S]
        return float(periods.std() / periods.mean()) if periods.size >= 2 else float("nan")

    @property
    def is_walk(self) -> bool:
        return len(self) >= MIN_STRIDES and self.cadence_cv <= MAX_CADENCE_CV

    @property
    def typical_period_s(self) -> float:
        """The median time from one lift-off to the next (NaN with fewer than two strides): a
        pause or a turn between two strides does not move it, as it moves the mean."""
        periods = np.diff(self.start_s)
        return float(np.median(periods)) if periods.size else float("nan")

    @property
    def is_gait(self) -> bool:
        """Walking, for the gait figures: MIN_STRIDES strides or more, GAIT_STEADY_SHARE of them
        within GAIT_PERIOD_SPREAD of the typical period; a pause or a turn in between allowed."""
        periods = np.diff(self.start_s)
        if len(self) < MIN_STRIDES:
            return False
        steady = (
            np.abs(periods - self.typical_period_s) <= GAIT_PERIOD_SPREAD * self.typical_period_s
        )
        return bool(steady.mean() >= GAIT_STEADY_SHARE)


def find_strides(time_s, acc_g, gyro_dps, sample_interval_s: float) -> Strides:
    """The foot strides of a recording (native units: g, °/s; ``sample_interval_s`` nominal)."""
    time_s, acc_g, gyro_dps = (
        np.asarray(time_s, float),
        np.asarray(acc_g, float),
        np.asarray(gyro_dps, float),
    )
    if len(time_s) < 2:
        return Strides(np.zeros(0), np.zeros(0))
    acc_g, gyro_dps = np.nan_to_num(acc_g), np.nan_to_num(gyro_dps)
    stance = StationaryDetector(ZUPT_PRESETS["foot"]).detect(acc_g, gyro_dps, sample_interval_s)
    change = np.diff(stance.astype(np.int8))
    lift_offs = np.flatnonzero(change == -1) + 1
    landings = np.flatnonzero(change == 1) + 1
    # pair each lift-off with the first landing after it (a motion phase)
    following = np.searchsorted(landings, lift_offs, side="right")
    has_landing = following < len(landings)
    lift_offs, landings = lift_offs[has_landing], landings[following[has_landing]]
    if not len(lift_offs):
        return Strides(np.zeros(0), np.zeros(0))
    gyro2 = np.einsum("ij,ij->i", gyro_dps, gyro_dps)
    acc2 = np.einsum("ij,ij->i", acc_g, acc_g)
    # peaks over each motion phase [lift-off, landing): reduceat over the interleaved edges, every
    # other result (the others are the stances)
    edges = np.column_stack([lift_offs, landings]).ravel()
    peak_gyro2 = np.maximum.reduceat(gyro2, edges)[::2]
    peak_acc2 = np.maximum.reduceat(acc2, edges)[::2]
    duration = time_s[landings] - time_s[lift_offs]
    low, high = STRIDE_SECONDS
    stride = (
        (duration > low)
        & (duration < high)
        & (peak_gyro2 > STRIDE_GYRO_DPS**2)
        & (peak_acc2 > STRIDE_ACC_G**2)
    )
    return Strides(time_s[lift_offs[stride]], time_s[landings[stride]])


def stances_seen(strides: Strides, time_s, stationary) -> int:
    """How many of the gaps between consecutive strides hold at least one stationary sample."""
    if len(strides) < 2:
        return 0
    seen = np.concatenate([[0], np.cumsum(np.asarray(stationary, dtype=np.int64))])
    first = np.searchsorted(time_s, strides.end_s[:-1], side="left")
    last = np.searchsorted(time_s, strides.start_s[1:], side="right")
    return int(np.count_nonzero(seen[last] - seen[first]))


def suggest_foot_preset(
    time_s,
    acc_g,
    gyro_dps,
    sample_interval_s: float,
    params: ZuptParams,
    strides: Strides | None = None,
) -> str | None:
    """A one-line reason to switch to the ``foot`` preset, or None.

    Suggests it when the recording is a foot-mounted walk and the detector with ``params`` finds a
    stance between fewer than half of its strides (so its velocity is never reset while walking).
    ``strides``: the recording's, when the caller has found them already.
    """
    if strides is None:
        strides = find_strides(time_s, acc_g, gyro_dps, sample_interval_s)
    if not strides.is_walk:
        return None
    stationary = StationaryDetector(params).detect(
        np.nan_to_num(np.asarray(acc_g, float)),
        np.nan_to_num(np.asarray(gyro_dps, float)),
        sample_interval_s,
    )
    gaps = len(strides) - 1
    seen = stances_seen(strides, np.asarray(time_s, float), stationary)
    if seen * 2 >= gaps:
        return None
    return (
        f"this looks like a foot-mounted walk ({len(strides)} strides at a steady cadence), and the "
        f"stationary detector finds a stance between only {seen} of {gaps} of them"
    )


def advise_foot_preset(block, profile=None, strides: Strides | None = None) -> str | None:
    """:func:`suggest_foot_preset` for a SampleBlock processed with ``profile``'s detector (None
    when the profile already asks for the foot preset); ``strides``: the block's, if found already
    (:func:`log_strides`)."""
    if zupt_preset(profile) == "foot" or not (block.has_sensor("acc") and block.has_sensor("gyro")):
        return None
    return suggest_foot_preset(
        block.time_s,
        block.acc_g,
        block.gyro_dps,
        nominal_interval_s(block.time_s),
        ZuptParams.from_profile(profile),
        strides,
    )


@dataclass(frozen=True)
class GaitSummary:
    """A foot-mounted walk in figures: its strides (of the foot that carries the sensor), their
    rate and their length on the ground, from the dead-reckoned positions."""

    strides: int
    stride_length_m: float  # mean ground distance the foot moved from one stance to the next
    stride_length_sd_m: float
    stride_time_s: (
        float  # typical time from one lift-off to the next (the median: pauses and turns left out)
    )
    swing_time_s: float  # mean motion phase, lift-off to landing
    cadence_strides_per_min: float  # 60 / stride_time_s: a walker's steps a minute are twice this

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def stride_displacements_m(strides: Strides, time_s, pos_m) -> np.ndarray:
    """(N, 3) ENU: where the foot moved in each stride, its position at landing less its position
    at lift-off (the stances between hold it still)."""
    time_s, pos_m = np.asarray(time_s, float), np.asarray(pos_m, float)
    # clipped: live, the strides come from the newest samples and the positions may lag them
    start = np.minimum(np.searchsorted(time_s, strides.start_s, side="left"), len(time_s) - 1)
    end = np.minimum(np.searchsorted(time_s, strides.end_s, side="left"), len(time_s) - 1)
    return pos_m[end] - pos_m[start]


def stride_lengths_m(strides: Strides, time_s, pos_m) -> np.ndarray:
    """Ground distance (E, N) the foot moved in each stride."""
    moved = stride_displacements_m(strides, time_s, pos_m)
    return np.hypot(moved[:, 0], moved[:, 1])


def summarise_gait(strides: Strides, time_s, pos_m) -> GaitSummary | None:
    """The figures of ``strides`` with the positions ``pos_m`` (N, 3) at ``time_s``; None for
    fewer than two strides."""
    if len(strides) < 2:
        return None
    lengths = stride_lengths_m(strides, time_s, pos_m)
    period = strides.typical_period_s
    return GaitSummary(
        strides=len(strides),
        stride_length_m=float(lengths.mean()),
        stride_length_sd_m=float(lengths.std()),
        stride_time_s=period,
        swing_time_s=float(np.mean(strides.end_s - strides.start_s)),
        cadence_strides_per_min=60.0 / period if period > 0 else float("nan"),
    )


def walk_gait(block, results, whole_walk: bool = True) -> GaitSummary | None:
    """The gait of a log with the positions of ``results``; ``whole_walk``: only when its strides
    make a walk (:attr:`Strides.is_gait`), else from two strides on (a stretch of one)."""
    strides = log_strides(block)
    if whole_walk and not strides.is_gait:
        return None
    return summarise_gait(strides, results.time_s, results.pos_m)


def log_strides(block) -> Strides:
    """The strides of a SampleBlock (none without both the accelerometer and the gyroscope)."""
    if len(block) < 2 or not (block.has_sensor("acc") and block.has_sensor("gyro")):
        return Strides.none()
    return find_strides(block.time_s, block.acc_g, block.gyro_dps, nominal_interval_s(block.time_s))


def describe_gait(gait: GaitSummary) -> str:
    """One line for people: "16 strides, 1.42 m a stride (sd 0.05 m), 52 strides/min"."""
    return (
        f"{gait.strides} strides, {gait.stride_length_m:.2f} m a stride (sd {gait.stride_length_sd_m:.2f} m), "
        f"{gait.cadence_strides_per_min:.0f} strides/min, swing {gait.swing_time_s:.2f} s"
    )


STRIDE_COLUMNS = (
    "stride",
    "lift_off_s",
    "landing_s",
    "swing_s",
    "period_s",
    "length_m",
    "east_m",
    "north_m",
    "up_m",
)
"""The strides file's columns: the stride's number, its lift-off and landing (s, the log's clock),
its motion phase and the time to the next lift-off (s; empty for the last), its length on the
ground (m) and the foot's displacement over it in ENU (m)."""


def write_strides_csv(path, strides: Strides, time_s, pos_m) -> int:
    """One row a stride (STRIDE_COLUMNS) into ``path``; returns the number of strides."""
    moved = stride_displacements_m(strides, time_s, pos_m)
    lengths = np.hypot(moved[:, 0], moved[:, 1])
    periods = np.append(np.diff(strides.start_s), np.nan)
    lines = [",".join(STRIDE_COLUMNS)]
    for k in range(len(strides)):
        period = "" if not np.isfinite(periods[k]) else f"{periods[k]:.6f}"
        lines.append(
            f"{k + 1},{strides.start_s[k]:.6f},{strides.end_s[k]:.6f},{strides.end_s[k] - strides.start_s[k]:.6f},"
            f"{period},{lengths[k]:.6f},{moved[k, 0]:.6f},{moved[k, 1]:.6f},{moved[k, 2]:.6f}"
        )
    from imuscope.core.files.outputs import replace_when_complete

    text = "\n".join(lines) + "\n"
    replace_when_complete(
        path, lambda partial: partial.write_text(text, encoding="utf-8", newline="")
    )
    return len(strides)
