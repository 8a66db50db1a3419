"""Sensors sampled at their own rates and instants put on one time base: the gyroscope's.

A phone or an x-IMU3 writes each sensor to its own file with its own time stamps. Stacking the
rows of all of them would give rows holding one sensor each, every other reading bridged (and
timestamps alone where a sensor is missing): the motion computed from that is wrong. Instead
each sensor is *interpolated* (linearly; quaternions by normalised linear interpolation on the
shorter arc) at the gyroscope's instants. Where a sensor has no reading on both sides within
``max_gap_s`` (before its first, after its last, or across a gap in its stream) the value is
left missing (NaN, invalid), never invented.
"""

from __future__ import annotations

import numpy as np

from imuscope.core.timebase import MAX_GAP_S


def sorted_stream(time_s: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rows with a finite time, in time order (stable), rows with a NaN value dropped."""
    time_s = np.asarray(time_s, dtype=float)
    values = np.asarray(values, dtype=float).reshape(len(time_s), -1)
    keep = np.isfinite(time_s) & np.all(np.isfinite(values), axis=1)
    order = np.argsort(time_s[keep], kind="stable")
    return time_s[keep][order], values[keep][order]


def stream_gap_s(time_s: np.ndarray) -> float:
    """The longest step across which a stream is interpolated: 3 median steps, at least MAX_GAP_S."""
    steps = np.diff(time_s)
    steps = steps[steps > 0]
    return max(MAX_GAP_S, 3.0 * float(np.median(steps))) if steps.size else MAX_GAP_S


def on_time_base(
    base_s: np.ndarray, time_s: np.ndarray, values: np.ndarray, max_gap_s: float | None = None
) -> np.ndarray:
    """``values`` (n, k) sampled at ``time_s`` (n,), linearly interpolated at ``base_s`` (m,):
    (m, k), NaN where no reading lies within ``max_gap_s`` on both sides."""
    base_s = np.asarray(base_s, dtype=float)
    time_s, values = sorted_stream(time_s, values)
    out = np.full((len(base_s), values.shape[1]), np.nan)
    if len(time_s) == 0:
        return out
    if max_gap_s is None:
        max_gap_s = stream_gap_s(time_s)
    after = np.searchsorted(time_s, base_s, side="left")  # first reading at or after each instant
    exact = (after < len(time_s)) & (time_s[np.minimum(after, len(time_s) - 1)] == base_s)
    before = np.clip(after - 1, 0, len(time_s) - 1)
    after_c = np.clip(after, 0, len(time_s) - 1)
    inside = (after > 0) & (after < len(time_s)) & (time_s[after_c] - time_s[before] <= max_gap_s)
    span = np.where(inside, time_s[after_c] - time_s[before], 1.0)
    weight = np.where(inside, (base_s - time_s[before]) / np.where(span > 0, span, 1.0), 0.0)[
        :, None
    ]
    blended = values[before] * (1.0 - weight) + values[after_c] * weight
    out[inside] = blended[inside]
    out[exact] = values[after_c][exact]
    return out


def quat_on_time_base(
    base_s: np.ndarray, time_s: np.ndarray, quat: np.ndarray, max_gap_s: float | None = None
) -> np.ndarray:
    """Unit quaternions (n, 4) at ``time_s`` interpolated at ``base_s`` (normalised linear
    interpolation, signs made continuous first so no step goes the long way round)."""
    time_s, quat = sorted_stream(time_s, quat)
    if len(quat):
        quat = quat / np.linalg.norm(quat, axis=1, keepdims=True)
        flips = np.concatenate([[1.0], np.sign(np.sum(quat[1:] * quat[:-1], axis=1))])
        flips[flips == 0] = 1.0
        quat = quat * np.cumprod(flips)[:, None]
    out = on_time_base(base_s, time_s, quat, max_gap_s)
    with np.errstate(invalid="ignore"):
        return out / np.linalg.norm(out, axis=1, keepdims=True)


def merged_block(
    gyro: tuple,
    acc: tuple | None = None,
    mag: tuple | None = None,
    true_quat: tuple | None = None,
    true_pos_m: tuple | None = None,
    extra: dict | None = None,
    acc_units: str = "m/s2",
    gyro_units: str = "rad/s",
    mag_units: str = "uT",
):
    """One SampleBlock on the gyroscope's time base from per-sensor (time_s, values) streams, all
    on one clock (s). ``acc_units`` "m/s2" or "g"; ``gyro_units`` "rad/s" or "deg/s"; ``mag_units``
    "uT" or "gauss". Time starts at 0 at the first gyroscope reading. ``extra``: name → (time_s,
    (n,) values) kept as extra columns."""
    from imuscope.core.samples import GRAVITY_MPS2, MICROTESLA_PER_GAUSS, SampleBlock

    base, gyro_values = sorted_stream(*gyro)
    base, first = np.unique(base, return_index=True)  # a repeated instant is one sample
    gyro_values = gyro_values[first]
    origin = base[0] if len(base) else 0.0
    fields = {
        "time_s": base - origin,
        "gyro_dps": gyro_values * (np.degrees(1.0) if gyro_units == "rad/s" else 1.0),
    }
    if acc is not None:
        fields["acc_g"] = on_time_base(base, *acc) / (GRAVITY_MPS2 if acc_units == "m/s2" else 1.0)
    if mag is not None:
        fields["mag_gauss"] = on_time_base(base, *mag) / (
            MICROTESLA_PER_GAUSS if mag_units == "uT" else 1.0
        )
    n = len(base)
    if true_quat is not None:
        fields["true_quat"] = quat_on_time_base(base, *true_quat)
        fields["true_pos_m"] = (
            on_time_base(base, *true_pos_m) if true_pos_m is not None else np.full((n, 3), np.nan)
        )
        fields["moving"] = np.ones(n, bool)
    fields["extra"] = {
        name: on_time_base(base, t, np.asarray(v, float).reshape(-1, 1))[:, 0]
        for name, (t, v) in (extra or {}).items()
    }
    return SampleBlock(**fields)
