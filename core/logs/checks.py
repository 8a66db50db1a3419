"""Checks that catch wrong data on every read: units and gravity, told from the readings.

A file says its units (or a reader assumes them), and a wrong one yields kilometres of
trajectory without a word. These checks look at what the readings *do*:

- the accelerometer's norm at rest is 1 g; ≈ 0 means gravity was removed (a "linear" or "user"
  acceleration, useless for attitude and dead reckoning), ≈ 9.8 means m/s² read as g, ≈ 0.1 g
  read as m/s²;
- the gyroscope's rate must turn the accelerometer's gravity direction as it turns: the scale
  (1, or 180/π either way: rad/s and deg/s confused) that best predicts the change is found;
- the compass's magnitude is the Earth's field, 0.2–0.7 G (20–70 µT): ≈ 100 times that is µT read
  as gauss, ≈ 1/100 the reverse;
- the time steps of an IMU are 0.1–1000 ms: steps of seconds or more are milliseconds,
  microseconds or nanoseconds read as seconds.

Each finding is a sentence saying what was seen and what to do, added to ``reader.warnings``.
Only the first ``CHECK_SAMPLES`` samples are looked at, so a long log costs nothing more.

:func:`trajectory_warnings` does the same after processing: a path the motion cannot have made.
"""

from __future__ import annotations

import numpy as np

from imuscope.core.samples import SampleBlock

CHECK_SAMPLES = 60_000
REST_GYRO_DPS = 8.0  # below this rate (as read) a sample may be at rest
WINDOWS_S = (
    0.4,
    0.15,
    0.05,
)  # stretches over which gyro-predicted and measured gravity directions are compared
EARTH_FIELD_GAUSS = (0.18, 0.75)
GRAVITY_REMOVED = "gravity removed:"  # how that finding starts


def check_reader(reader) -> list[str]:
    """Run :func:`check_block` on the start of ``reader``'s samples; findings go into its warnings."""
    from imuscope.core.errors import LogFormatError

    block = getattr(reader, "_block", None)
    if block is None:
        blocks, count = [], 0
        try:
            for part in reader.iter_blocks(16384):
                blocks.append(part)
                count += len(part)
                if count >= CHECK_SAMPLES:
                    break
        except LogFormatError:
            pass  # the rows up to the bad line are checked; the read itself reports the line
        block = SampleBlock.concat(blocks)
    found = check_block(block.take(slice(0, CHECK_SAMPLES)), getattr(reader, "header", {}) or {})
    if any(message.startswith(GRAVITY_REMOVED) for message in found) and isinstance(
        getattr(reader, "header", None), dict
    ):
        reader.header["acc_gravity_removed"] = (
            True  # processing refuses it (app/commands/process.py)
        )
    for message in found:
        reader.warn(f"{reader.path}: {message}")
    return found


def check_block(block: SampleBlock, header: dict | None = None) -> list[str]:
    """The likely mistakes in ``block``'s units, as sentences (empty when all looks right)."""
    header = header or {}
    found = []
    for check in (_time_steps, _accelerometer, _gyro_units, _compass):
        message = check(block, header)
        if message:
            found.append(message)
    return found


def _time_steps(block: SampleBlock, header: dict) -> str | None:
    steps = np.diff(block.time_s)
    steps = steps[steps > 0]
    if steps.size < 10:
        return None
    step = float(np.median(steps))
    if step > 2.0:
        # the unit that makes the step most like an IMU's (closest to 10 ms on a log scale)
        unit = min(
            ((1e3, "milliseconds"), (1e6, "microseconds"), (1e9, "nanoseconds")),
            key=lambda item: abs(np.log10(step / item[0] / 0.01)),
        )[1]
        return (
            f"the samples are {step:g} s apart (median): an IMU samples every 0.1–1000 ms, so the time "
            f"column is likely in {unit}, read as seconds; convert the time column (or use --map with its unit)"
        )
    if step < 5e-5:
        return (
            f"the samples are {step * 1e6:.3g} µs apart (median): faster than any IMU here; the time column "
            f"is likely in larger units than it was read in (seconds read as ms or µs)"
        )
    return None


def _rest(block: SampleBlock) -> np.ndarray:
    gyro_norm = np.linalg.norm(block.gyro_dps, axis=1)
    acc_norm = np.linalg.norm(block.acc_g, axis=1)
    finite = np.isfinite(acc_norm) & block.acc_valid
    still = finite & np.isfinite(gyro_norm) & (gyro_norm < REST_GYRO_DPS)
    return still if np.count_nonzero(still) >= 20 else finite


def _accelerometer(block: SampleBlock, header: dict) -> str | None:
    if not block.has_sensor("acc"):
        return None
    rest = _rest(block)
    if not rest.any():
        return None
    norm_g = float(np.median(np.linalg.norm(block.acc_g[rest], axis=1)))
    if 0.07 < norm_g < 0.14:
        return (
            f"the accelerometer reads {norm_g:.3f} g at rest: its values are g read as m/s²; "
            f"map the column's unit as g"
        )
    if norm_g < 0.35:
        named = " (the file says so)" if header.get("acc_gravity_removed") else ""
        return (
            f"{GRAVITY_REMOVED} the accelerometer reads {norm_g:.2f} g at rest, not 1 g{named} — "
            f"a 'linear' or 'user' acceleration. Attitude and dead reckoning need the reading with gravity: "
            f"export the total/raw accelerometer (Sensor Logger: TotalAcceleration or Accelerometer + Gravity; "
            f"phyphox: 'Acceleration with g')"
        )
    if 7.0 < norm_g < 12.5:
        return (
            f"the accelerometer reads {norm_g:.2f} g at rest: its values are m/s² read as g; "
            f"convert them (÷ 9.81) or map the column's unit as m/s²"
        )
    if abs(norm_g - 1.0) > 0.1:
        return (
            f"the accelerometer reads {norm_g:.2f} g at rest, expected 1 g: check its unit and scale "
            f"(calibrate the accelerometer)"
        )
    return None


def _gyro_units(block: SampleBlock, header: dict) -> str | None:
    """rad/s and deg/s confused: which scale of the gyro best turns gravity as the accelerometer sees it."""
    if not (block.has_sensor("acc") and block.has_sensor("gyro")) or len(block) < 50:
        return None
    steps = np.diff(block.time_s)
    steps = steps[steps > 0]
    if not steps.size:
        return None
    dt = float(np.median(steps))
    if not (5e-5 < dt < 2.0):
        return None  # the time check speaks first
    usable = block.acc_valid & block.gyro_valid
    acc = block.acc_g
    norm = np.linalg.norm(acc, axis=1)
    rest_norm = np.nanmedian(norm[usable]) if usable.any() else np.nan
    if not np.isfinite(rest_norm) or rest_norm < 0.35:
        return None  # no gravity to follow
    # windows where gravity turned a few degrees and the board did not accelerate much; shorter
    # windows for fast motion (a fast turn or a foot turns gravity more than 60° in 0.4 s)
    found = None
    for window_s in WINDOWS_S:
        k = max(2, int(round(window_s / dt)))
        starts = np.arange(0, len(block) - k, max(1, k // 2))
        ends = starts + k
        good = np.array([usable[a : b + 1].all() for a, b in zip(starts, ends)], bool)
        calm = (np.abs(norm[starts] - rest_norm) < 0.15 * rest_norm) & (
            np.abs(norm[ends] - rest_norm) < 0.15 * rest_norm
        )
        a0 = acc[starts] / norm[starts, None]
        a1 = acc[ends] / norm[ends, None]
        turned = np.degrees(np.arccos(np.clip(np.sum(a0 * a1, axis=1), -1, 1)))
        pick = good & calm & (turned > 4.0) & (turned < 60.0)
        if found is None or np.count_nonzero(pick) > np.count_nonzero(found[4]):
            found = (window_s, k, starts, (a0, a1), pick, turned)
        if np.count_nonzero(pick) >= 20:
            break
    window_s, k, starts, (a0, a1), pick, turned = found
    if np.count_nonzero(pick) < 5:
        return None
    from scipy.spatial.transform import (
        Rotation,
    )  # only for a log that turns: a still one needs no scipy

    turned_deg = float(np.median(turned[pick][:400]))
    starts, a0, a1 = starts[pick][:400], a0[pick][:400], a1[pick][:400]
    rates = np.deg2rad(block.gyro_dps)
    step_dt = np.diff(block.time_s, prepend=block.time_s[0])
    errors = {}
    for scale in (1.0, np.pi / 180.0, 180.0 / np.pi):
        turn = Rotation.identity(len(starts))
        for offset in range(1, k + 1):
            i = starts + offset
            turn = turn * Rotation.from_rotvec(rates[i] * scale * step_dt[i, None])
        predicted = turn.inv().apply(a0)  # a fixed world vector seen from the turned body
        errors[scale] = float(
            np.median(np.degrees(np.arccos(np.clip(np.sum(predicted * a1, axis=1), -1, 1))))
        )
    best = min(errors, key=errors.get)
    if best == 1.0 or errors[best] > 0.75 * errors[1.0]:  # clearly better, not a toss-up
        return None
    if errors[best] > 0.5 * turned_deg:
        # the other scale does not explain the turn either: the accelerometer's direction moved
        # with the motion's own acceleration (a figure-8, a swing), not with a rotation to follow
        return None
    if best > 1.0:
        return (
            f"the gyroscope turns too little to follow gravity as the accelerometer sees it (median error "
            f"{errors[1.0]:.1f}° over {window_s} s, {errors[best]:.1f}° if ×57.3): its values are rad/s read "
            f"as deg/s; map the gyroscope's unit as rad/s"
        )
    return (
        f"the gyroscope turns far too much to follow gravity as the accelerometer sees it (median error "
        f"{errors[1.0]:.1f}° over {window_s} s, {errors[best]:.1f}° if ÷57.3): its values are deg/s read "
        f"as rad/s; map the gyroscope's unit as deg/s"
    )


def _compass(block: SampleBlock, header: dict) -> str | None:
    if not block.has_sensor("mag"):
        return None
    field = float(np.median(np.linalg.norm(block.mag_gauss[block.mag_valid], axis=1)))
    low, high = EARTH_FIELD_GAUSS
    if low <= field <= high:
        return None
    if 100 * low <= field <= 100 * high:
        return (
            f"the compass reads {field:.1f} G: the Earth's field is 0.25–0.65 G, so its values are µT read "
            f"as gauss; map the compass's unit as µT"
        )
    if low / 100 <= field <= high / 100:
        return (
            f"the compass reads {field * 1e3:.2f} mG: its values are gauss read as µT (or a 100× scale "
            f"error); map the compass's unit as gauss"
        )
    return (
        f"the compass reads {field:.3g} G, the Earth's field is 0.25–0.65 G: check its unit, or calibrate "
        f"it (a strong magnet or a normalised unit)"
    )


# --- after processing ---------------------------------------------------------------------------
HAND_HELD_TOP_SPEED_MPS = 15.0  # above a sprinter's 12 m/s and a running foot's swing; a hand-held or worn IMU stays below
MEAN_SPEED_MPS = 4.0  # a run; over a whole log a walk or a hand-held motion is well below it


def trajectory_warnings(trajectory: dict) -> list[str]:
    """Warnings for a trajectory no hand-held or worn motion makes (``trajectory``: the
    ``summarise_trajectory(...).as_dict()`` figures)."""
    found = []
    duration = trajectory.get("duration_s") or 0.0
    path = trajectory.get("path_m") or 0.0
    top = trajectory.get("top_speed_mps") or 0.0
    if top > HAND_HELD_TOP_SPEED_MPS:
        found.append(
            f"top speed {top:.1f} m/s: beyond what a hand-held or worn IMU reaches "
            f"({HAND_HELD_TOP_SPEED_MPS:g} m/s) unless it rode a vehicle; the position is unreliable — "
            f"check the units (imuscope info), the accelerometer's calibration, or use a ZUPT preset for a foot"
        )
    if duration > 10 and path / duration > MEAN_SPEED_MPS:
        found.append(
            f"{path:,.0f} m in {duration:.0f} s ({path / duration:.1f} m/s on average): more than a "
            f"walk or a hand-held motion makes; the dead reckoning drifted — check the units and calibration"
        )
    return found
